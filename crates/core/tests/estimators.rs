//! The estimators against the paper's identities: Lemma 2 (and its MUDE twin, eq. 19) in
//! continuous time and exactly in sampled time, exact recovery of constants, and the GMO = MUDE
//! equivalence. The signals are a known smooth arm motion with a known torque, so the true
//! `eps` and `d` are computed in closed form from `F' = M q'' + M' q'`. Every residual goes
//! through [`err`], so a NaN fails the check instead of being skipped by `f64::max`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use usde_core::estimator::{Estimator, Gmo, Mude, Ndo, NdoScheme, StateVector, Usde};
use usde_core::filter::LowPass;
use usde_core::model::{Needs, RobotModel, Scara, Terms};
use usde_core::signal::Measurement;
use usde_core::Vector;

/// The largest absolute entry, or infinity if any entry is NaN or infinite.
fn err<const N: usize>(v: Vector<N>) -> f64 {
    if v.iter().all(|x| x.is_finite()) {
        v.amax()
    } else {
        f64::INFINITY
    }
}

/// The terms at `y` that `E` declares it reads ([`Estimator::NEEDS`]), every other one NaN: an
/// estimator that reads a term it does not declare (which a loop would leave stale) fails.
fn terms_at<E: Estimator<2>>(arm: &Scara, y: &Measurement<2>) -> Terms<2> {
    let all = arm.terms(&y.q, &y.qd, Needs::ALL);
    let n = E::NEEDS;
    let v = |keep: bool, x: Vector<2>| if keep { x } else { Vector::repeat(f64::NAN) };
    let m = |keep: bool, x: nalgebra::Matrix2<f64>| {
        if keep {
            x
        } else {
            nalgebra::Matrix2::repeat(f64::NAN)
        }
    };
    Terms {
        momentum: v(n.momentum, all.momentum),
        h: v(n.h, all.h),
        beta: v(n.beta, all.beta),
        mass: m(n.mass, all.mass),
        mass_dot: m(n.mass_dot, all.mass_dot),
        bias: v(n.bias, all.bias),
        ..all
    }
}

/// A smooth motion `q(t)` with `q'`, `q''`, starting at rest (`q'(0) = 0`, so `F(0) = 0` and
/// Lemma 2 holds from `t = 0`, as in the paper's zero initial conditions).
fn motion(t: f64) -> (Vector<2>, Vector<2>, Vector<2>) {
    let q = Vector::<2>::new(0.2 + 0.8 * (1.0 - (1.3 * t).cos()), 0.6 * (0.7 * t).cos());
    let qd = Vector::<2>::new(0.8 * 1.3 * (1.3 * t).sin(), -0.6 * 0.7 * (0.7 * t).sin());
    let qdd = Vector::<2>::new(0.8 * 1.69 * (1.3 * t).cos(), -0.6 * 0.49 * (0.7 * t).cos());
    (q, qd, qdd)
}

fn torque(t: f64) -> Vector<2> {
    Vector::<2>::new((3.0 * t).sin(), 0.5 * (2.0 * t).cos() + 0.1)
}

/// `F'(t) = M q'' + M' q'` for the motion.
fn f_dot(arm: &Scara, t: f64) -> Vector<2> {
    let (q, qd, qdd) = motion(t);
    arm.mass_matrix(&q) * qdd + arm.mass_matrix_dot(&q, &qd) * qd
}

fn y(t: f64) -> Measurement<2> {
    let (q, qd, _) = motion(t);
    Measurement::new(q, qd)
}

/// RK4 of an estimator state together with a reference filter `k x' + x = u(t)`, along the
/// known motion under `tau(t)`; calls `check(t, estimate, x)` at every step.
fn integrate<E: Estimator<2>>(
    est: &E,
    arm: &Scara,
    k: f64,
    tau: impl Fn(f64) -> Vector<2>,
    u: impl Fn(f64) -> Vector<2>,
    t_end: f64,
    mut check: impl FnMut(f64, Vector<2>, Vector<2>),
) {
    let h = 1e-4;
    let mut s = est.initial_state(&terms_at::<E>(arm, &y(0.0)));
    let mut x = Vector::<2>::zeros();
    let rate = |t: f64, s: &E::State, x: &Vector<2>| {
        (
            est.derivative(s, &terms_at::<E>(arm, &y(t)), &tau(t)),
            (u(t) - x) / k,
        )
    };
    let steps = (t_end / h).round() as usize;
    for i in 0..steps {
        let t = i as f64 * h;
        let (a1, b1) = rate(t, &s, &x);
        let (a2, b2) = rate(
            t + h / 2.0,
            &s.add_scaled(h / 2.0, &a1),
            &(x + b1 * h / 2.0),
        );
        let (a3, b3) = rate(
            t + h / 2.0,
            &s.add_scaled(h / 2.0, &a2),
            &(x + b2 * h / 2.0),
        );
        let (a4, b4) = rate(t + h, &s.add_scaled(h, &a3), &(x + b3 * h));
        s = s
            .add_scaled(h / 6.0, &a1)
            .add_scaled(h / 3.0, &a2)
            .add_scaled(h / 3.0, &a3)
            .add_scaled(h / 6.0, &a4);
        x += (b1 + (b2 + b3) * 2.0 + b4) * (h / 6.0);
        let t1 = t + h;
        check(t1, est.estimate(&s, &terms_at::<E>(arm, &y(t1))), x);
    }
}

#[test]
fn lemma_2_usde_equals_filtered_eps_in_continuous_time() {
    let arm = Scara::paper();
    let k = 0.01;
    let eps = |t: f64| f_dot(&arm, t) - torque(t); // (5): F' = tau + eps
    let mut worst = 0.0_f64;
    integrate(
        &Usde::new(k).unwrap(),
        &arm,
        k,
        torque,
        eps,
        2.0,
        |_, eps_hat, eps_f| {
            worst = worst.max(err(eps_hat - eps_f));
        },
    );
    assert!(worst < 1e-9, "eps_hat - eps_f reached {worst}");
}

#[test]
fn lemma_2_fails_for_a_wrong_gain() {
    // The same check with 1/k replaced by 1/(1.01 k) in the estimate must fail: the test above
    // can tell a right estimator from a slightly wrong one.
    let arm = Scara::paper();
    let k = 0.01;
    let wrong = Usde::new(1.01 * k).unwrap();
    let eps = |t: f64| f_dot(&arm, t) - torque(t);
    let mut worst = 0.0_f64;
    integrate(&wrong, &arm, k, torque, eps, 2.0, |_, e, x| {
        worst = worst.max(err(e - x))
    });
    assert!(worst > 1e-3);
}

#[test]
fn eq_19_mude_equals_filtered_d_in_continuous_time() {
    let arm = Scara::paper();
    let k = 0.02;
    let d = |t: f64| {
        let (q, qd, _) = motion(t);
        f_dot(&arm, t) + arm.h(&q, &qd) - torque(t) // (3): F' + H = tau + d
    };
    let mut worst = 0.0_f64;
    integrate(
        &Mude::new(k).unwrap(),
        &arm,
        k,
        torque,
        d,
        2.0,
        |_, d_hat, d_f| {
            worst = worst.max(err(d_hat - d_f));
        },
    );
    assert!(worst < 1e-9, "d_hat - d_f reached {worst}");
}

#[test]
fn gmo_with_k_o_equal_i_over_k_is_the_mude_in_continuous_time() {
    let arm = Scara::paper();
    let k = 0.02;
    let d = |t: f64| {
        let (q, qd, _) = motion(t);
        f_dot(&arm, t) + arm.h(&q, &qd) - torque(t)
    };
    let mut worst = 0.0_f64;
    integrate(
        &Gmo::<2>::with_filter_constant(k).unwrap(),
        &arm,
        k,
        torque,
        d,
        2.0,
        |_, r, d_f| {
            worst = worst.max(err(r - d_f));
        },
    );
    assert!(worst < 1e-8, "GMO r - MUDE d_f reached {worst}");
}

#[test]
fn constant_lumped_term_and_constant_disturbance_recovered_in_continuous_time() {
    let arm = Scara::paper();
    let k = 0.02;
    let e = Vector::<2>::new(0.7, -1.3);
    // tau chosen so that eps = F' - tau is exactly the constant e.
    let tau_usde = |t: f64| f_dot(&arm, t) - e;
    let mut last = Vector::<2>::zeros();
    integrate(
        &Usde::new(k).unwrap(),
        &arm,
        k,
        tau_usde,
        |_| e,
        1.0,
        |_, eps_hat, _| {
            last = eps_hat;
        },
    );
    assert!(err(last - e) < 1e-9, "USDE {last:?} vs {e:?}");
    // tau chosen so that d = F' + H - tau is the constant e.
    let tau_mude = |t: f64| {
        let (q, qd, _) = motion(t);
        f_dot(&arm, t) + arm.h(&q, &qd) - e
    };
    for_each_d_estimator(&arm, k, tau_mude, e);
}

fn for_each_d_estimator(arm: &Scara, k: f64, tau: impl Fn(f64) -> Vector<2> + Copy, d: Vector<2>) {
    let mut last = Vector::<2>::zeros();
    integrate(
        &Mude::new(k).unwrap(),
        arm,
        k,
        tau,
        |_| d,
        1.0,
        |_, x, _| last = x,
    );
    assert!(err(last - d) < 1e-9, "MUDE {last:?}");
    integrate(
        &Ndo::new(50.0).unwrap(),
        arm,
        k,
        tau,
        |_| d,
        1.0,
        |_, x, _| last = x,
    );
    assert!(err(last - d) < 1e-9, "NDO {last:?}");
}

/// Random measurements and torques: the discrete identities are algebraic, they hold for any
/// sequence.
fn random_sequence(n: usize) -> Vec<(Measurement<2>, Vector<2>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    (0..n)
        .map(|_| {
            let mut v = |s: f64| Vector::<2>::from_fn(|_, _| rng.gen_range(-s..s));
            (Measurement::new(v(3.0), v(2.0)), v(5.0))
        })
        .collect()
}

/// Periods of 1 ms +- 20 %, seeded.
fn jittered_periods(n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    (0..n).map(|_| 1e-3 * rng.gen_range(0.8..1.2)).collect()
}

/// The USDE sampled over `periods` on `seq`; checks at every sample after the first
/// `eps_hat[n] = a eps_hat[n-1] + (1 - a) ((F[n] - F[n-1]) / h - tau[n-1])`, `a = exp(-h/k)`,
/// and returns the worst relative residual.
fn lemma_2_residual(k: f64, seq: &[(Measurement<2>, Vector<2>)], periods: &[f64]) -> f64 {
    let arm = Scara::paper();
    let usde = Usde::new(k).unwrap();
    let mut m = Estimator::<2>::memory(&usde);
    let mut prev: Option<(Vector<2>, Vector<2>, Vector<2>)> = None; // (eps_hat, F, tau)
    let mut worst = 0.0_f64;
    for ((y, tau), &h) in seq.iter().zip(periods) {
        let tau_prev = prev.map_or(Vector::zeros(), |p| p.2);
        let t = terms_at::<Usde>(&arm, y);
        let eps_hat = usde.step(&mut m, &t, h, &tau_prev);
        if let Some((e_prev, f_prev, t_prev)) = prev {
            let a = (-h / k).exp();
            let eps_bar = (t.momentum - f_prev) / h - t_prev;
            let rhs = e_prev * a + eps_bar * (1.0 - a);
            worst = worst.max(err(eps_hat - rhs) / (1.0 + eps_hat.amax()));
        }
        prev = Some((eps_hat, t.momentum, *tau));
    }
    worst
}

#[test]
fn discrete_lemma_2_holds_to_rounding() {
    let seq = random_sequence(2000);
    let worst = lemma_2_residual(0.3, &seq, &[1.25e-3; 2000]);
    assert!(worst < 1e-12, "discrete Lemma 2 residual {worst}");
}

#[test]
fn discrete_lemma_2_holds_to_rounding_on_jittered_periods() {
    let seq = random_sequence(2000);
    let worst = lemma_2_residual(0.3, &seq, &jittered_periods(2000));
    assert!(
        worst < 1e-12,
        "discrete Lemma 2 residual on 1 ms +- 20 %: {worst}"
    );
}

#[test]
fn the_filtered_momentum_form_is_not_exact_when_the_period_changes() {
    // SPEC section 7: eps_hat = (1 - a)/h (F - F_f) - tau_f with the gain following h breaks
    // the discrete Lemma 2 (the F_f terms stop cancelling); this is why the estimator keeps
    // eps_hat and F[n-1] instead. Same check as above, on that realization.
    let arm = Scara::paper();
    let k = 0.3;
    let seq = random_sequence(2000);
    let periods = jittered_periods(2000);
    let (mut f_f, mut tau_f) = (Vector::<2>::zeros(), Vector::<2>::zeros());
    let mut prev: Option<(Vector<2>, Vector<2>, Vector<2>)> = None;
    let mut worst = 0.0_f64;
    for ((y, tau), &h) in seq.iter().zip(&periods) {
        let a = (-h / k).exp();
        let tau_prev = prev.map_or(Vector::zeros(), |p| p.2);
        tau_f = tau_f * a + tau_prev * (1.0 - a);
        let f = arm.momentum(&y.q, &y.qd);
        let eps_hat = (f - f_f) * ((1.0 - a) / h) - tau_f;
        f_f = f_f * a + f * (1.0 - a);
        if let Some((e_prev, f_prev, t_prev)) = prev {
            let rhs = e_prev * a + ((f - f_prev) / h - t_prev) * (1.0 - a);
            worst = worst.max(err(eps_hat - rhs) / (1.0 + eps_hat.amax()));
        }
        prev = Some((eps_hat, f, *tau));
    }
    assert!(
        worst > 1e-4,
        "the F_f form was expected to break, residual {worst}"
    );
}

fn mude_identity_residual(periods: &[f64]) -> f64 {
    // d_hat[n] = a d_hat[n-1] + (1 - a) ((F[n] - F[n-1]) / h + H[n-1] - tau[n-1])
    let arm = Scara::paper();
    let k = 0.3;
    let mude = Mude::new(k).unwrap();
    let seq = random_sequence(periods.len());
    let mut m = Estimator::<2>::memory(&mude);
    let mut prev: Option<(Vector<2>, Vector<2>, Vector<2>, Vector<2>)> = None;
    let mut worst = 0.0_f64;
    for ((y, tau), &h) in seq.iter().zip(periods) {
        let tau_prev = prev.map_or(Vector::zeros(), |p| p.3);
        let t = terms_at::<Mude>(&arm, y);
        let d_hat = mude.step(&mut m, &t, h, &tau_prev);
        if let Some((d_prev, f_prev, h_prev, t_prev)) = prev {
            let a = (-h / k).exp();
            let rhs = d_prev * a + ((t.momentum - f_prev) / h + h_prev - t_prev) * (1.0 - a);
            worst = worst.max(err(d_hat - rhs) / (1.0 + d_hat.amax()));
        }
        prev = Some((d_hat, t.momentum, t.h, *tau));
    }
    worst
}

#[test]
fn discrete_mude_identity_holds_to_rounding() {
    let worst = mude_identity_residual(&[1.25e-3; 2000]);
    assert!(worst < 1e-12, "discrete MUDE identity residual {worst}");
    let worst = mude_identity_residual(&jittered_periods(2000));
    assert!(
        worst < 1e-12,
        "discrete MUDE identity residual, jittered: {worst}"
    );
}

#[test]
fn sampled_usde_recovers_a_constant_exactly() {
    // Torques such that the interval average of eps is exactly e: the estimate reaches e to
    // rounding once a^n has died out, on a fixed and on a jittered period.
    let arm = Scara::paper();
    let k = 0.01;
    let usde = Usde::new(k).unwrap();
    let e = Vector::<2>::new(-0.4, 2.5);
    for periods in [vec![1e-3; 400], jittered_periods(400)] {
        let mut t = 0.0;
        let ys: Vec<Measurement<2>> = periods
            .iter()
            .map(|h| {
                let here = y(t);
                t += h;
                here
            })
            .collect();
        let mut m = Estimator::<2>::memory(&usde);
        let mut tau_prev = Vector::zeros();
        let mut eps_hat = Vector::zeros();
        for n in 0..ys.len() {
            // The interval that ends at sample n is periods[n - 1] long.
            let h = if n == 0 { periods[0] } else { periods[n - 1] };
            eps_hat = usde.step(&mut m, &terms_at::<Usde>(&arm, &ys[n]), h, &tau_prev);
            if n + 1 < ys.len() {
                let df =
                    arm.momentum(&ys[n + 1].q, &ys[n + 1].qd) - arm.momentum(&ys[n].q, &ys[n].qd);
                tau_prev = df / periods[n] - e; // F' = tau + eps, tau held
            }
        }
        assert!(err(eps_hat - e) < 1e-11, "{eps_hat:?}");
    }
}

#[test]
fn sampled_coefficients_tend_to_continuous_ones() {
    // (1 - a)/h -> 1/k as h -> 0, and the exact filter matches the ODE for a held input.
    let k: f64 = 0.05;
    let lp = LowPass::new(k).unwrap();
    for h in [1e-2, 1e-3, 1e-4] {
        let a = lp.pole(h);
        assert!(((1.0 - a) / h - 1.0 / k).abs() < 0.6 * h / (k * k));
    }
    // x(h) for x(0) = 0, u = 1: 1 - exp(-h/k).
    let a = lp.pole(0.02);
    assert!((a - (-0.02_f64 / k).exp()).abs() < 1e-16);
}

#[test]
fn ndo_forward_euler_margin_on_the_scara_at_800_hz() {
    // SPEC section 3: eigenvalues of L near 800 1/s, so Ts lambda_max near 1 at 800 Hz.
    let arm = Scara::paper();
    let ndo = Ndo::new(50.0).unwrap().with_scheme(NdoScheme::ForwardEuler);
    let ts = 1.25e-3;
    let worst = (0..200)
        .map(|i| ndo.euler_margin(&arm, &Vector::<2>::new(0.0, i as f64 * 0.0314), ts))
        .fold(0.0, f64::max);
    assert!(worst > 0.8 && worst < 2.0, "Ts lambda_max = {worst}");
    // sigma = 150 crosses Euler's limit of 2.
    let fast = Ndo::new(150.0).unwrap();
    assert!(fast.euler_margin(&arm, &Vector::<2>::new(0.0, 0.0), ts) > 2.0);
}

#[test]
fn parameters_are_validated() {
    use usde_core::controller::{MudeControl, UsdeControl};
    use usde_core::error::{diagonal, Error};
    use usde_core::Matrix;
    assert_eq!(
        Usde::new(0.0).unwrap_err(),
        Error::NonPositive {
            name: "k",
            value: 0.0
        }
    );
    assert_eq!(
        Mude::new(f64::INFINITY).unwrap_err(),
        Error::NotFinite { name: "k" }
    );
    assert!(matches!(
        Ndo::new(0.0),
        Err(Error::NonPositive { name: "sigma", .. })
    ));
    let not_pd = Matrix::<2>::new(1.0, 2.0, 2.0, 1.0);
    assert_eq!(
        Gmo::new(not_pd).unwrap_err(),
        Error::NotPositiveDefinite { name: "K_O" }
    );
    assert_eq!(
        UsdeControl::new(not_pd, Matrix::identity()).unwrap_err(),
        Error::NotPositiveDefinite { name: "K1" }
    );
    assert_eq!(
        MudeControl::new(Matrix::identity(), -Matrix::<2>::identity()).unwrap_err(),
        Error::NotPositiveDefinite { name: "eta" }
    );
    assert_eq!(
        diagonal::<f64, 2>("K", &[5.0, 5.0, 5.0]).unwrap_err(),
        Error::DimensionMismatch {
            name: "K",
            expected: 2,
            got: 3
        }
    );
    assert!(usde_core::control_loop::SampledLoop::new(
        Usde::new(0.1).unwrap(),
        UsdeControl::<2>::new(Matrix::identity(), Matrix::identity()).unwrap(),
        -1e-3
    )
    .is_err());
}

#[test]
fn ndo_exponential_scheme_stays_stable_where_euler_diverges() {
    // The observer alone, sampled at 800 Hz along a known motion, with sigma = 150:
    // Ts lambda_max(L) > 2, so forward Euler's update |1 - Ts lambda| > 1 grows without bound,
    // while the frozen-gain exponential update is a contraction for every Ts.
    let arm = Scara::paper();
    let ts = 1.25e-3;
    let d = Vector::<2>::new(0.3, -0.2);
    let run = |scheme: NdoScheme| {
        let ndo = Ndo::new(150.0).unwrap().with_scheme(scheme);
        let mut m = Estimator::<2>::memory(&ndo);
        let mut worst = 0.0_f64;
        let mut last = Vector::zeros();
        for n in 0..2000 {
            let t = n as f64 * ts;
            // The torque that makes d constant along the motion, held over the last period.
            let tau_prev = if n == 0 {
                Vector::zeros()
            } else {
                let tp = t - ts / 2.0;
                let (q, qd, _) = motion(tp);
                f_dot(&arm, tp) + arm.h(&q, &qd) - d
            };
            last = ndo.step(&mut m, &terms_at::<Ndo>(&arm, &y(t)), ts, &tau_prev);
            worst = worst.max(err(last));
        }
        (worst, err(last - d))
    };
    let (euler_peak, _) = run(NdoScheme::ForwardEuler);
    let (exp_peak, exp_err) = run(NdoScheme::Exponential);
    assert!(
        euler_peak.is_nan() || euler_peak >= 1e6,
        "forward Euler should diverge, peak {euler_peak}"
    );
    assert!(
        exp_peak < 10.0 && exp_err < 0.05,
        "exponential: peak {exp_peak}, final error {exp_err}"
    );
}
