//! Closed-loop properties on the simulated SCARA and on a constant-inertia arm.

use usde_core::prelude::*;
use usde_sim::disturbance::Additive;
use usde_sim::plant::Plant;
use usde_sim::reference::Trajectory;
use usde_sim::sensor::SensorModel;
use usde_sim::simulate::{self, ContinuousTiming, SampledTiming};
use usde_sim::{Kind, Scenario, Trace};

const PAPER_SIM: &str = include_str!("../../../scenarios/paper-sim.toml");
const EXP_SINE: &str = include_str!("../../../scenarios/paper-exp-sine.toml");

fn scenario(text: &str, edits: &[(&str, &str)]) -> Scenario {
    let mut text = text.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "edit target {from:?} missing");
        text = text.replacen(from, to, 1);
    }
    Scenario::from_toml("test", &text).unwrap()
}

fn run(s: &Scenario, kind: Kind) -> usde_sim::RunResult {
    s.run(kind, &|_| {}).unwrap()
}

fn metrics(s: &Scenario, kind: Kind) -> usde_sim::Metrics {
    run(s, kind).metrics.expect("a finished run has metrics")
}

#[test]
fn paper_sim_pd_is_clearly_worse_than_every_estimator() {
    let s = scenario(PAPER_SIM, &[]);
    let pd = metrics(&s, Kind::Pd);
    for kind in [Kind::Ndo, Kind::Usde, Kind::Mude] {
        let m = metrics(&s, kind);
        for j in 0..2 {
            assert!(
                pd.rmse_e[j] > 1.5 * m.rmse_e[j],
                "joint {j}: PD rmse {} vs {} {}",
                pd.rmse_e[j],
                kind.name(),
                m.rmse_e[j]
            );
            assert!(pd.max_abs_e_late[j] > 10.0 * m.max_abs_e_late[j]);
        }
    }
}

/// Theorem 1 from `t0`: `|eps~(t)| <= sqrt(|eps~(t0)|^2 e^{-(t - t0)/k} + k^2 lambda^2)` with
/// `lambda = sup |eps'|` over `[t0, end]` (the theorem holds from any start time; from
/// `t0 = 0.5 s` the start-up transient does not inflate `lambda`). Returns the smallest
/// `1 - |eps~| / bound` over `[t0, end]`: negative if the bound is violated, NaN-safe.
fn theorem_1_margin(tr: &Trace, estimate: &[Vec<f64>], k: f64, t0: f64) -> f64 {
    let norm = |i: usize, a: &[Vec<f64>], b: &[Vec<f64>]| {
        ((a[0][i] - b[0][i]).powi(2) + (a[1][i] - b[1][i]).powi(2)).sqrt()
    };
    let start = tr.t.iter().position(|&t| t >= t0).unwrap();
    let lambda = finite_max(
        (start + 1..tr.len())
            .map(|i| norm(i, &tr.eps, &shifted(&tr.eps)) / (tr.t[i] - tr.t[i - 1])),
    );
    let e0 = norm(start, &tr.eps, estimate);
    assert!(
        lambda > 0.0 && lambda.is_finite() && e0.is_finite(),
        "lambda {lambda}, e0 {e0}"
    );
    let mut margin = f64::INFINITY;
    for i in start..tr.len() {
        let err = norm(i, &tr.eps, estimate);
        let bound = (e0 * e0 * (-(tr.t[i] - t0) / k).exp() + k * k * lambda * lambda).sqrt();
        let m = 1.0 - err / bound;
        margin = if m.is_nan() {
            f64::NEG_INFINITY
        } else {
            margin.min(m)
        };
    }
    margin
}

#[test]
fn theorem_1_bound_holds_on_paper_sim() {
    let s = scenario(PAPER_SIM, &[]);
    let tr = run(&s, Kind::Usde).trace;
    let k = 0.01;
    let margin = theorem_1_margin(&tr, &tr.estimate, k, 0.5);
    println!("Theorem 1 on paper-sim over [0.5 s, 20 s]: smallest 1 - |eps~|/bound = {margin:.3}");
    assert!(
        margin > 0.1,
        "the USDE's error comes within {margin} of Theorem 1's bound"
    );
    // An "estimator" that returns half of eps violates it: the check can fail.
    let half: Vec<Vec<f64>> = tr
        .eps
        .iter()
        .map(|c| c.iter().map(|x| 0.5 * x).collect())
        .collect();
    let margin_half = theorem_1_margin(&tr, &half, k, 0.5);
    assert!(
        margin_half < 0.0,
        "0.5 eps passed Theorem 1 with margin {margin_half}"
    );
}

/// `a` shifted by one sample (a[i-1] at i), for finite differences.
fn shifted(a: &[Vec<f64>]) -> Vec<Vec<f64>> {
    a.iter()
        .map(|c| std::iter::once(c[0]).chain(c.iter().copied()).collect())
        .collect()
}

#[test]
fn gmo_and_mude_agree_in_continuous_time_and_part_when_sampled() {
    let s = scenario(PAPER_SIM, &[("duration = 20.0", "duration = 8.0")]);
    let (g, m) = (run(&s, Kind::Gmo), run(&s, Kind::Mude));
    let cont = max_diff(&g.trace.estimate, &m.trace.estimate);
    // The README claims 5e-13 N m: test what is claimed.
    assert!(cont < 5e-13, "continuous GMO - MUDE = {cont}");

    let s = scenario(EXP_SINE, &[("duration = 10.0", "duration = 8.0")]);
    let (g, m) = (run(&s, Kind::Gmo), run(&s, Kind::Mude));
    let sampled = max_diff(&g.trace.estimate, &m.trace.estimate);
    let rms: f64 = rms_diff(&g.trace.estimate, &m.trace.estimate);
    println!("GMO - MUDE at 800 Hz (paper-exp-sine, 8 s): max {sampled:.3e} N m, rms {rms:.3e} N m; continuous: max {cont:.3e}");
    assert!(
        sampled > 100.0 * cont && sampled < 0.5,
        "sampled difference {sampled}"
    );
}

/// The largest of `values`, or infinity if any is NaN or infinite (`f64::max` skips NaN).
fn finite_max(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(0.0, |worst, x| {
        if x.is_finite() {
            worst.max(x)
        } else {
            f64::INFINITY
        }
    })
}

fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    finite_max(
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs())),
    )
}

fn rms_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let (mut s, mut n) = (0.0, 0);
    for (x, y) in a.iter().zip(b) {
        for (p, q) in x.iter().zip(y) {
            s += (p - q).powi(2);
            n += 1;
        }
    }
    (s / n as f64).sqrt()
}

#[test]
fn ndo_at_800_hz_is_stable_and_past_eulers_limit_only_the_exponential_scheme_is() {
    // sigma = 50 at 800 Hz: stable with both schemes (Ts lambda_max(L) is about 1, see the
    // core test `ndo_forward_euler_margin_on_the_scara_at_800_hz`).
    for scheme in ["exponential", "forward-euler"] {
        let s = scenario(
            EXP_SINE,
            &[(
                "sigma = 50.0",
                &format!("sigma = 50.0\nndo_scheme = \"{scheme}\""),
            )],
        );
        let m = metrics(&s, Kind::Ndo);
        assert!(m.rmse_e.iter().all(|e| *e < 0.1), "{scheme}: {m:?}");
    }
    // sigma = 150: Ts lambda_max(L) > 2, past Euler's limit. Euler diverges; the exact update
    // of d_hat' = L (d - d_hat) stays stable and keeps tracking.
    let fast = |scheme: &str| {
        scenario(
            EXP_SINE,
            &[(
                "sigma = 50.0",
                &format!("sigma = 150.0\nndo_scheme = \"{scheme}\""),
            )],
        )
    };
    assert!(matches!(
        fast("forward-euler").run(Kind::Ndo, &|_| {}),
        Err(usde_sim::SimError::Diverged { .. })
    ));
    let m = metrics(&fast("exponential"), Kind::Ndo);
    assert!(m.rmse_e.iter().all(|e| *e < 0.1), "{m:?}");
}

#[test]
fn same_seed_same_output_and_another_seed_differs() {
    let noisy = |seed: u64| {
        scenario(
            EXP_SINE,
            &[
                ("duration = 10.0", "duration = 2.0"),
                ("seed = 1", &format!("seed = {seed}\nnoise_std = 1e-4")),
            ],
        )
    };
    for kind in Kind::ALL {
        let a = run(&noisy(7), kind).trace;
        let b = run(&noisy(7), kind).trace;
        assert!(a == b, "{} is not reproducible", kind.name());
        let c = run(&noisy(8), kind).trace;
        assert!(a != c, "{}: the seed has no effect", kind.name());
    }
}

#[test]
fn sampled_converges_to_continuous_as_the_period_shrinks() {
    // Exact sensors, no additive disturbance: the only difference is the sampling.
    let cont = scenario(
        PAPER_SIM,
        &[
            ("duration = 20.0", "duration = 4.0"),
            ("output_every = 1e-3", "output_every = 4e-3"),
        ],
    );
    for kind in [Kind::Usde, Kind::Mude, Kind::Ndo] {
        let reference = run(&cont, kind).trace;
        let mut errors = Vec::new();
        for ts in ["2e-3", "1e-3", "5e-4", "2.5e-4"] {
            let text = PAPER_SIM
                .replace("duration = 20.0", "duration = 4.0")
                .replace(
                    "mode = \"continuous\"\nstep = 1e-4\noutput_every = 1e-3",
                    &format!(
                        "mode = \"sampled\"\nperiod = {ts}\nsubsteps = 10\noutput_every = 4e-3"
                    ),
                );
            let s = Scenario::from_toml("test", &text).unwrap();
            let tr = run(&s, kind).trace;
            assert_eq!(tr.len(), reference.len());
            errors.push(max_diff(&tr.q, &reference.q));
        }
        println!(
            "{}: max |q_sampled - q_continuous| for Ts = 2, 1, 0.5, 0.25 ms: {errors:?}",
            kind.name()
        );
        for w in errors.windows(2) {
            assert!(
                w[1] < 0.7 * w[0],
                "{}: error did not fall with Ts: {errors:?}",
                kind.name()
            );
        }
    }
}

/// A Cartesian arm: constant inertia, no Coriolis, constant gravity. `H = G` is constant, so
/// `eps = d - G` is constant whenever `d` is.
#[derive(Debug, Clone, Copy)]
struct ConstantInertia;

impl RobotModel<2> for ConstantInertia {
    type Kinematics = ();
    fn data(&self) -> Data<2, f64, ()> {
        Data::new(())
    }
    fn mass_matrix(&self, _q: &Vector<2>) -> Matrix<2> {
        Matrix::<2>::new(2.0, 0.3, 0.3, 1.0)
    }
    fn mass_matrix_dot(&self, _q: &Vector<2>, _qd: &Vector<2>) -> Matrix<2> {
        Matrix::zeros()
    }
    fn coriolis_matrix(&self, _q: &Vector<2>, _qd: &Vector<2>) -> Matrix<2> {
        Matrix::zeros()
    }
    fn gravity(&self, _q: &Vector<2>) -> Vector<2> {
        Vector::<2>::new(3.0, -1.0)
    }
}

fn constant_plant(d: Vector<2>) -> Plant<ConstantInertia, 2> {
    Plant {
        model: ConstantInertia,
        friction: None,
        additive: vec![Additive::Constant { value: d }],
        torque_limits: None,
    }
}

#[test]
fn constant_terms_are_recovered_exactly_while_tracking_in_both_modes() {
    let d = Vector::<2>::new(0.8, -0.5);
    let eps = d - ConstantInertia.gravity(&Vector::zeros());
    let plant = constant_plant(d);
    let reference = Trajectory::Sine {
        amplitude: Vector::<2>::new(1.0, 1.0),
        omega: 1.0,
    };
    let (k5, eta) = (Matrix::<2>::identity() * 5.0, Matrix::<2>::identity());
    let k = 0.01;
    let last_error = |tr: &Trace, truth: Vector<2>| {
        let i = tr.len() - 1;
        finite_max((0..2).map(|j| (tr.estimate[j][i] - truth[j]).abs()))
    };
    let timing = ContinuousTiming {
        duration: 1.0,
        step: 1e-4,
        output_every: 10,
    };
    let usde = ContinuousLoop::new(Usde::new(k).unwrap(), UsdeControl::new(k5, eta).unwrap());
    let tr =
        simulate::continuous(&plant, &ConstantInertia, &usde, &reference, timing, &|_| {}).unwrap();
    assert!(
        last_error(&tr, eps) < 1e-10,
        "continuous USDE: {}",
        last_error(&tr, eps)
    );
    let mude = ContinuousLoop::new(Mude::new(k).unwrap(), MudeControl::new(k5, eta).unwrap());
    let tr =
        simulate::continuous(&plant, &ConstantInertia, &mude, &reference, timing, &|_| {}).unwrap();
    assert!(
        last_error(&tr, d) < 1e-10,
        "continuous MUDE: {}",
        last_error(&tr, d)
    );

    // Sampled at 800 Hz, exact sensors.
    fn sampled<E: Estimator<2>, C: Controller<2>>(
        lp: SampledLoop<E, C, 2>,
        plant: &Plant<ConstantInertia, 2>,
        reference: &Trajectory<2>,
    ) -> Trace {
        let timing = SampledTiming {
            duration: 1.0,
            substeps: 10,
            output_every: 1,
        };
        let (exact, model) = (SensorModel::EXACT, &ConstantInertia);
        simulate::sampled(plant, model, &lp, exact, reference, timing, &|_| {}).unwrap()
    }
    let usde = SampledLoop::new(
        Usde::new(k).unwrap(),
        UsdeControl::new(k5, eta).unwrap(),
        1.25e-3,
    );
    let e = last_error(&sampled(usde.unwrap(), &plant, &reference), eps);
    assert!(e < 1e-10, "sampled USDE: {e}");
    let mude = SampledLoop::new(
        Mude::new(k).unwrap(),
        MudeControl::new(k5, eta).unwrap(),
        1.25e-3,
    );
    let e = last_error(&sampled(mude.unwrap(), &plant, &reference), d);
    assert!(e < 1e-10, "sampled MUDE: {e}");
}

#[test]
fn discrete_lemma_2_on_the_simulated_plant() {
    // eps_hat[n] = a eps_hat[n-1] + (1 - a) eps_bar[n-1] to rounding, where
    // eps_bar[n-1] = (F[n] - F[n-1]) / Ts - tau[n-1]; and eps_bar is the interval average of the
    // true eps (checked against the trapezoid rule on eps under the held tau[n-1]).
    use usde_sim::disturbance::{Friction, FrictionSign};
    let ts = 5e-4;
    let text = PAPER_SIM
        .replace("duration = 20.0", "duration = 3.0")
        .replace(
            "mode = \"continuous\"\nstep = 1e-4\noutput_every = 1e-3",
            &format!("mode = \"sampled\"\nperiod = {ts}\nsubsteps = 10"),
        );
    let s = Scenario::from_toml("test", &text).unwrap();
    let tr = run(&s, Kind::Usde).trace;
    let arm = Scara::paper();
    let friction = Friction {
        ell: 0.1,
        zeta: Vector::<2>::new(0.541, 0.876),
        psi: Vector::<2>::new(0.0676, 0.088),
        sign: FrictionSign::Paper,
    };
    let a = (-ts / 0.01_f64).exp();
    let col = |c: &Vec<Vec<f64>>, i: usize| Vector::<2>::new(c[0][i], c[1][i]);
    let (mut identity, mut avg_err, mut avg_norm) = (0.0_f64, 0.0_f64, 0.0_f64);
    for n in 1..tr.len() {
        let (q0, v0, q1, v1) = (
            col(&tr.q, n - 1),
            col(&tr.dq, n - 1),
            col(&tr.q, n),
            col(&tr.dq, n),
        );
        let tau = col(&tr.tau, n - 1);
        let eps_bar = (arm.momentum(&q1, &v1) - arm.momentum(&q0, &v0)) / ts - tau;
        let rhs = col(&tr.estimate, n - 1) * a + eps_bar * (1.0 - a);
        identity = finite_max([identity, (col(&tr.estimate, n) - rhs).amax()]);
        assert!(rhs.iter().all(|x| x.is_finite()));
        let eps = |q: &Vector<2>, v: &Vector<2>| friction.torque(v, &tau) - arm.h(q, v);
        let trapezoid = (eps(&q0, &v0) + eps(&q1, &v1)) / 2.0;
        avg_err += (eps_bar - trapezoid).norm_squared();
        avg_norm += trapezoid.norm_squared();
    }
    assert!(
        identity < 1e-11,
        "discrete Lemma 2 residual on the plant: {identity}"
    );
    let rel = (avg_err / avg_norm).sqrt();
    assert!(
        rel < 1e-3,
        "eps_bar vs the trapezoid average of eps: relative rms {rel}"
    );
}

#[test]
fn progress_adds_up_to_the_samples_in_batches() {
    use std::sync::atomic::{AtomicU64, Ordering};
    for text in [EXP_SINE, PAPER_SIM] {
        let s = scenario(text, &[]);
        let (sum, calls) = (AtomicU64::new(0), AtomicU64::new(0));
        let run = s
            .run(Kind::Usde, &|n| {
                sum.fetch_add(n, Ordering::Relaxed);
                calls.fetch_add(1, Ordering::Relaxed);
            })
            .unwrap();
        // Every output sample after the first is reported, a few hundred at a time.
        let samples = run.trace.len() as u64 - 1;
        assert_eq!(sum.into_inner(), samples, "{}", s.name());
        assert_eq!(calls.into_inner(), samples.div_ceil(256), "{}", s.name());
    }
}
