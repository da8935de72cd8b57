//! The estimators against the paper's identities: Lemma 2 (and its MUDE twin, eq. 19) in
//! continuous time and exactly in sampled time, exact recovery of constants, and the GMO = MUDE
//! equivalence. The signals are a known smooth arm motion with a known torque, so the true
//! `eps` and `d` are computed in closed form from `F' = M q'' + M' q'`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use usde_core::estimator::{Estimator, Gmo, Mude, Ndo, NdoScheme, Sampled, StateVector, Usde};
use usde_core::filter::LowPass;
use usde_core::model::{RobotModel, Scara};
use usde_core::signal::Measurement;
use usde_core::Vector;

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
    let mut s = est.initial_state(arm, &y(0.0));
    let mut x = Vector::<2>::zeros();
    let rate = |t: f64, s: &E::State, x: &Vector<2>| {
        (est.derivative(arm, s, &y(t), &tau(t)), (u(t) - x) / k)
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
        check(t1, est.estimate(arm, &s, &y(t1)), x);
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
            worst = worst.max((eps_hat - eps_f).amax());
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
        worst = worst.max((e - x).amax())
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
            worst = worst.max((d_hat - d_f).amax());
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
            worst = worst.max((r - d_f).amax());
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
    assert!((last - e).amax() < 1e-9, "USDE {last:?} vs {e:?}");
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
    assert!((last - d).amax() < 1e-9, "MUDE {last:?}");
    integrate(
        &Ndo::new(50.0).unwrap(),
        arm,
        k,
        tau,
        |_| d,
        1.0,
        |_, x, _| last = x,
    );
    assert!((last - d).amax() < 1e-9, "NDO {last:?}");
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

#[test]
fn discrete_lemma_2_holds_to_rounding() {
    // eps_hat[n] = a eps_hat[n-1] + (1 - a) ((F[n] - F[n-1]) / Ts - tau[n-1])
    let arm = Scara::paper();
    let (k, ts) = (0.3, 1.25e-3);
    let usde = Sampled::new(Usde::new(k).unwrap(), ts).unwrap();
    let a = (-ts / k).exp();
    let seq = random_sequence(2000);
    let mut s = usde.initial_state(&arm, &seq[0].0);
    let mut prev: Option<(Vector<2>, Vector<2>, Vector<2>)> = None; // (eps_hat, F, tau)
    let mut worst = 0.0_f64;
    for (y, tau) in &seq {
        let tau_prev = prev.map_or(Vector::zeros(), |p| p.2);
        let eps_hat = usde.step(&arm, &mut s, y, &tau_prev);
        let f = arm.momentum(&y.q, &y.qd);
        if let Some((e_prev, f_prev, t_prev)) = prev {
            let eps_bar = (f - f_prev) / ts - t_prev;
            let rhs = e_prev * a + eps_bar * (1.0 - a);
            worst = worst.max((eps_hat - rhs).amax() / (1.0 + eps_hat.amax()));
        }
        prev = Some((eps_hat, f, *tau));
    }
    assert!(worst < 1e-12, "discrete Lemma 2 residual {worst}");
}

#[test]
fn discrete_mude_identity_holds_to_rounding() {
    // d_hat[n] = a d_hat[n-1] + (1 - a) ((F[n] - F[n-1]) / Ts + H[n-1] - tau[n-1])
    let arm = Scara::paper();
    let (k, ts) = (0.3, 1.25e-3);
    let mude = Sampled::new(Mude::new(k).unwrap(), ts).unwrap();
    let a = (-ts / k).exp();
    let seq = random_sequence(2000);
    let mut s = mude.initial_state(&arm, &seq[0].0);
    let mut prev: Option<(Vector<2>, Vector<2>, Vector<2>, Vector<2>)> = None;
    let mut worst = 0.0_f64;
    for (y, tau) in &seq {
        let tau_prev = prev.map_or(Vector::zeros(), |p| p.3);
        let d_hat = mude.step(&arm, &mut s, y, &tau_prev);
        let f = arm.momentum(&y.q, &y.qd);
        let h = arm.h(&y.q, &y.qd);
        if let Some((d_prev, f_prev, h_prev, t_prev)) = prev {
            let rhs = d_prev * a + ((f - f_prev) / ts + h_prev - t_prev) * (1.0 - a);
            worst = worst.max((d_hat - rhs).amax() / (1.0 + d_hat.amax()));
        }
        prev = Some((d_hat, f, h, *tau));
    }
    assert!(worst < 1e-12, "discrete MUDE identity residual {worst}");
}

#[test]
fn sampled_usde_recovers_a_constant_exactly() {
    // Torques such that the interval average of eps is exactly e: the estimate reaches e to
    // rounding once a^n has died out.
    let arm = Scara::paper();
    let (k, ts) = (0.01, 1e-3);
    let usde = Sampled::new(Usde::new(k).unwrap(), ts).unwrap();
    let e = Vector::<2>::new(-0.4, 2.5);
    let ys: Vec<Measurement<2>> = (0..400).map(|n| y(n as f64 * ts)).collect();
    let mut s = usde.initial_state(&arm, &ys[0]);
    let mut tau_prev = Vector::zeros();
    let mut eps_hat = Vector::zeros();
    for n in 0..ys.len() {
        eps_hat = usde.step(&arm, &mut s, &ys[n], &tau_prev);
        if n + 1 < ys.len() {
            let df = arm.momentum(&ys[n + 1].q, &ys[n + 1].qd) - arm.momentum(&ys[n].q, &ys[n].qd);
            tau_prev = df / ts - e; // F' = tau + eps, tau held
        }
    }
    assert!((eps_hat - e).amax() < 1e-11, "{eps_hat:?}");
}

#[test]
fn sampled_coefficients_tend_to_continuous_ones() {
    // (1 - a)/Ts -> 1/k as Ts -> 0, and the exact filter matches the ODE for a held input.
    let k = 0.05;
    let lp = LowPass::new(k).unwrap();
    for ts in [1e-2, 1e-3, 1e-4] {
        let a = lp.discrete(ts).unwrap().a();
        assert!(((1.0 - a) / ts - 1.0 / k).abs() < 0.6 * ts / (k * k));
    }
    // x(Ts) for x(0) = 0, u = 1: 1 - exp(-Ts/k).
    let d = lp.discrete(0.02).unwrap();
    let x = d.next(&Vector::<1>::zeros(), &Vector::<1>::new(1.0));
    assert!((x[0] - (1.0 - (-0.02_f64 / k).exp())).abs() < 1e-16);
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
        diagonal::<2>("K", &[5.0, 5.0, 5.0]).unwrap_err(),
        Error::DimensionMismatch {
            name: "K",
            expected: 2,
            got: 3
        }
    );
    assert!(Sampled::<Usde, 2>::new(Usde::new(0.1).unwrap(), -1e-3).is_err());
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
        let ndo = Sampled::new(Ndo::new(150.0).unwrap().with_scheme(scheme), ts).unwrap();
        let mut s = ndo.initial_state(&arm, &y(0.0));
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
            last = ndo.step(&arm, &mut s, &y(t), &tau_prev);
            worst = worst.max(last.amax());
        }
        (worst, (last - d).amax())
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
