//! The hardware step of `SampledLoop` (SPEC section 7): bad samples change no estimator state
//! and the loop goes on bit for bit as if they had not happened; the reject policies; the
//! statuses; the applied torque fed to the estimator; velocity differentiated in the loop.

use usde_core::prelude::*;

mod common;
use common::err;

/// A smooth, known motion sampled at the given tick times, with a jittered period.
fn inputs(n: usize) -> Vec<(Input<2>, Reference<2>)> {
    let mut t = 0.0;
    (0..n)
        .map(|i| {
            let dt = if i == 0 {
                1e-3
            } else {
                1e-3 * (1.0 + 0.2 * (((i * 37) % 11) as f64 / 5.0 - 1.0))
            };
            t += dt;
            let q = Vector::<2>::new(0.3 * (1.3 * t).sin(), 0.5 - 0.4 * (0.7 * t).cos());
            let qd = Vector::<2>::new(0.39 * (1.3 * t).cos(), 0.28 * (0.7 * t).sin());
            let r = Reference {
                q: Vector::<2>::new(0.3 * t.sin(), 0.4),
                qd: Vector::<2>::new(0.3 * t.cos(), 0.0),
                qdd: Vector::<2>::new(-0.3 * t.sin(), 0.0),
            };
            (Input::new(q, qd, dt), r)
        })
        .collect()
}

/// Runs `lp` over `seq`, returning every output.
fn run<R: RobotModel<2>, E: Estimator<2>, C: Controller<2>>(
    lp: &SampledLoop<E, C, 2>,
    arm: &R,
    seq: &[(Input<2>, Reference<2>)],
) -> Vec<LoopOutput<2>> {
    let mut state = lp.init_state(arm);
    seq.iter()
        .map(|(input, r)| lp.step(arm, &mut state, input, r))
        .collect()
}

/// Corrupts ticks of `seq`: returns the corrupted sequence and, for each tick, whether its time
/// still counts (every bad sample but a bad `dt`).
/// (A loop that differentiates positions ignores the input's `qd`, so only positions, torques and
/// periods are corrupted for it.)
fn corrupt(
    seq: &[(Input<2>, Reference<2>)],
    measured_velocity: bool,
) -> (Vec<(Input<2>, Reference<2>)>, Vec<Option<Status>>) {
    let mut out = seq.to_vec();
    let mut expected = vec![None; seq.len()];
    let bad = |i: usize, input: &mut Input<2>| -> Status {
        let case = match i % 6 {
            1 | 3 if !measured_velocity => i % 6 - 1,
            c => c,
        };
        match case {
            0 => {
                input.q[1] = f64::NAN;
                Status::NotFinite {
                    signal: Signal::Position,
                    joint: 1,
                }
            }
            1 => {
                input.qd[0] = f64::INFINITY;
                Status::NotFinite {
                    signal: Signal::Velocity,
                    joint: 0,
                }
            }
            2 => {
                input.q[0] = 7.0; // beyond the bound of 5
                Status::OutOfBounds {
                    signal: Signal::Position,
                    joint: 0,
                }
            }
            3 => {
                input.qd[1] = -60.0; // beyond the bound of 50
                Status::OutOfBounds {
                    signal: Signal::Velocity,
                    joint: 1,
                }
            }
            4 => {
                input.tau_applied = Some(Vector::<2>::new(0.0, f64::NAN));
                Status::NotFinite {
                    signal: Signal::AppliedTorque,
                    joint: 1,
                }
            }
            _ => {
                input.dt = if i % 12 == 5 { f64::NAN } else { -1e-3 };
                Status::BadPeriod
            }
        }
    };
    // Single bad ticks and a run of four.
    for i in [
        37, 120, 121, 122, 123, 250, 251, 400, 401, 402, 403, 404, 405, 406,
    ] {
        expected[i] = Some(bad(i, &mut out[i].0));
    }
    (out, expected)
}

/// The same sequence without the bad ticks: the tick after a run of bad ones closes the whole
/// interval (its `dt` is the sum of theirs, added in the same order), except for bad periods,
/// whose time is not counted.
fn without_bad(
    seq: &[(Input<2>, Reference<2>)],
    expected: &[Option<Status>],
) -> (Vec<(Input<2>, Reference<2>)>, Vec<usize>) {
    let mut out = Vec::new();
    let mut kept = Vec::new();
    let mut pending: Option<f64> = None;
    for (i, (input, r)) in seq.iter().enumerate() {
        match expected[i] {
            Some(Status::BadPeriod) => {}
            Some(_) => pending = Some(pending.map_or(input.dt, |p| p + input.dt)),
            None => {
                let mut input = *input;
                if let Some(p) = pending.take() {
                    // The loop adds this tick's dt to the bad ticks' sum, in this order.
                    input.dt += p; // IEEE addition commutes: bit-identical to the loop's sum
                }
                out.push((input, *r));
                kept.push(i);
            }
        }
    }
    (out, kept)
}

fn check_bit_identical<R: RobotModel<2>, E: Estimator<2>, C: Controller<2>>(
    name: &str,
    arm: &R,
    e: E,
    c: C,
    velocity: Velocity,
) {
    let lp = SampledLoop::new(e, c, 1e-3)
        .unwrap()
        .with_bounds(Vector::repeat(5.0), Vector::repeat(50.0))
        .unwrap()
        .with_torque_limits(Vector::<2>::new(30.0, 20.0))
        .unwrap()
        .with_velocity(velocity)
        .unwrap();
    let seq = inputs(600);
    let (bad_seq, expected) = corrupt(&seq, velocity == Velocity::Measured);
    let with_bad = run(&lp, arm, &bad_seq);
    let (clean_seq, kept) = without_bad(&bad_seq, &expected);
    let clean = run(&lp, arm, &clean_seq);
    let mut last_good: Option<LoopOutput<2>> = None;
    for (i, out) in with_bad.iter().enumerate() {
        match expected[i] {
            Some(status) => {
                assert_eq!(out.status, status, "{name}: tick {i}");
                let held = last_good.expect("the first ticks are good");
                assert_eq!(out.tau, held.tau, "{name}: tick {i} holds the torque");
                assert_eq!(
                    out.estimate, held.estimate,
                    "{name}: tick {i} keeps the estimate"
                );
            }
            None => {
                assert_eq!(out.status, Status::Ok, "{name}: tick {i}");
                last_good = Some(*out);
            }
        }
    }
    for (j, &i) in kept.iter().enumerate() {
        // Bit for bit: the same torque and estimate as the loop that never saw the bad ticks.
        assert_eq!(with_bad[i], clean[j], "{name}: tick {i}");
    }
    assert!(with_bad.iter().all(|o| o.tau.iter().all(|t| t.is_finite())));
}

#[test]
fn after_bad_samples_the_loop_goes_on_bit_for_bit_as_if_they_had_not_happened() {
    let (k, eta) = (Matrix::<2>::identity() * 5.0, Matrix::<2>::identity());
    let mc = MudeControl::new(k, eta).unwrap();
    let uc = UsdeControl::new(k, eta).unwrap();
    let arm = Scara::paper();
    let chain = common::two_link_chain();
    for velocity in [Velocity::Measured, Velocity::FromPosition { filter: 0.002 }] {
        check_bit_identical("usde", &arm, Usde::new(0.02).unwrap(), uc, velocity);
        check_bit_identical("mude", &arm, Mude::new(0.02).unwrap(), mc, velocity);
        check_bit_identical(
            "gmo",
            &arm,
            Gmo::with_filter_constant(0.02).unwrap(),
            mc,
            velocity,
        );
        check_bit_identical("ndo", &arm, Ndo::new(50.0).unwrap(), mc, velocity);
        check_bit_identical("pd", &arm, NoEstimator, mc, velocity);
        check_bit_identical(
            "usde, chain",
            &chain,
            Usde::new(0.02).unwrap(),
            uc,
            velocity,
        );
        check_bit_identical(
            "mude, chain",
            &chain,
            Mude::new(0.02).unwrap(),
            mc,
            velocity,
        );
    }
}

/// The USDE with (15) at 1 kHz: `k = 0.02`, `K1 = 5 I`, `eta = I`.
fn paper_usde_loop() -> SampledLoop<Usde, UsdeControl<2>, 2> {
    let (k, eta) = (Matrix::<2>::identity() * 5.0, Matrix::<2>::identity());
    SampledLoop::new(
        Usde::new(0.02).unwrap(),
        UsdeControl::new(k, eta).unwrap(),
        1e-3,
    )
    .unwrap()
}

#[test]
fn the_comparison_above_can_fail() {
    // Feeding the bad ticks' period to the clean run as separate ticks (instead of one
    // interval) changes the outputs: the bit-for-bit check is not vacuous.
    let lp = paper_usde_loop();
    let arm = Scara::paper();
    let seq = inputs(300);
    let mut bad = seq.clone();
    bad[100].0.q[0] = f64::NAN;
    let a = run(&lp, &arm, &bad);
    let mut skipped = seq.clone();
    skipped.remove(100); // the next tick keeps its own dt: 1 ms of time lost
    let b = run(&lp, &arm, &skipped);
    assert_ne!(a[150].tau, b[149].tau);
}

#[test]
fn zero_policy_returns_zero_and_the_estimator_sees_the_zero_it_applied() {
    let arm = Scara::paper();
    let lp = paper_usde_loop().with_on_reject(OnReject::Zero);
    let seq = inputs(50);
    let mut state = lp.init_state(&arm);
    for (input, r) in &seq[..20] {
        lp.step(&arm, &mut state, input, r);
    }
    let tau_19 = state.memory.tau;
    assert!(tau_19.amax() > 0.0);
    let before = state;
    let mut bad = seq[20].0;
    bad.q[0] = f64::NAN;
    let out = lp.step(&arm, &mut state, &bad, &seq[20].1);
    assert_eq!(out.tau, Vector::<2>::zeros());
    assert!(matches!(out.status, Status::NotFinite { .. }));
    assert_eq!(
        state.estimator, before.estimator,
        "the estimator changed on a rejected tick"
    );
    // The sample at 21 closes an interval of dt20 + dt21 over which the drive applied tau[19],
    // then zero: the estimator is fed that average. The same tick given that average as the
    // drive's report over one interval of the same length gives the same estimate.
    let (dt20, dt21) = (seq[20].0.dt, seq[21].0.dt);
    let out = lp.step(&arm, &mut state, &seq[21].0, &seq[21].1);
    assert_eq!(out.status, Status::Ok);
    let mut direct = before;
    let average = tau_19 * (dt20 / (dt20 + dt21));
    let mut input = seq[21].0.with_applied(average);
    input.dt = dt20 + dt21;
    let expected = lp.step(&arm, &mut direct, &input, &seq[21].1);
    assert!(
        err(out.estimate - expected.estimate) < 1e-9,
        "{:?} vs {:?}",
        out.estimate,
        expected.estimate
    );
    // ... which differs from holding tau[19] (the other policy's average).
    let mut held = before;
    let mut input = seq[21].0;
    input.dt = dt20 + dt21;
    let other = lp.step(&arm, &mut held, &input, &seq[21].1);
    assert!((other.estimate - expected.estimate).amax() > 1e-3);
}

#[test]
fn the_estimator_is_fed_the_reported_torque_not_the_command() {
    let arm = Scara::paper();
    let lp = paper_usde_loop()
        .with_torque_limits(Vector::<2>::new(2.0, 1.0))
        .unwrap();
    let seq = inputs(200);
    // Reporting exactly the loop's own clamped command changes nothing, bit for bit.
    let own = run(&lp, &arm, &seq);
    let mut state = lp.init_state(&arm);
    let mut last = Vector::<2>::zeros();
    for (i, (input, r)) in seq.iter().enumerate() {
        let out = lp.step(&arm, &mut state, &input.with_applied(last), r);
        assert_eq!(out, own[i], "tick {i}");
        assert!(out.tau[0].abs() <= 2.0 && out.tau[1].abs() <= 1.0);
        last = out.tau;
    }
    // Reporting another torque changes the estimate by (1 - a) times the difference.
    let mut s1 = lp.init_state(&arm);
    let mut s2 = lp.init_state(&arm);
    let _ = lp.step(&arm, &mut s1, &seq[0].0, &seq[0].1);
    let _ = lp.step(&arm, &mut s2, &seq[0].0, &seq[0].1);
    let delta = Vector::<2>::new(0.5, -0.25);
    let reported = s1.memory.tau + delta;
    let a = lp.step(&arm, &mut s1, &seq[1].0, &seq[1].1);
    let b = lp.step(&arm, &mut s2, &seq[1].0.with_applied(reported), &seq[1].1);
    let pole = (-seq[1].0.dt / 0.02_f64).exp();
    let expected = a.estimate - delta * (1.0 - pole);
    assert!(
        err(b.estimate - expected) < 1e-12,
        "{:?} vs {expected:?}",
        b.estimate
    );
}

#[test]
fn velocity_from_position_is_the_filtered_backward_difference() {
    let (k, eta) = (Matrix::<2>::identity() * 5.0, Matrix::<2>::identity());
    let arm = Scara::paper();
    let filter = 0.002;
    let lp = SampledLoop::new(NoEstimator, MudeControl::new(k, eta).unwrap(), 1e-3)
        .unwrap()
        .with_velocity(Velocity::FromPosition { filter })
        .unwrap();
    let seq = inputs(100);
    let mut state = lp.init_state(&arm);
    let mut v = Vector::<2>::zeros();
    let mut q_prev = Vector::<2>::zeros();
    for (i, (input, r)) in seq.iter().enumerate() {
        // The measured q' is garbage on purpose: it must be ignored.
        let mut input = *input;
        input.qd = Vector::repeat(1e3);
        lp.step(&arm, &mut state, &input, r);
        if i > 0 {
            let a = (-input.dt / filter).exp();
            v = v * a + (input.q - q_prev) / input.dt * (1.0 - a);
        }
        q_prev = input.q;
        assert_eq!(state.memory.qd, v, "tick {i}");
        assert_eq!(
            state.data.terms.qd, v,
            "tick {i}: the tick's dynamics use it"
        );
    }
}

#[test]
fn bad_configuration_is_refused() {
    let lp = paper_usde_loop();
    assert!(matches!(
        lp.with_torque_limits(Vector::<2>::new(1.0, 0.0)),
        Err(Error::NonPositive {
            name: "torque_limits",
            ..
        })
    ));
    assert!(matches!(
        lp.with_bounds(Vector::<2>::new(1.0, f64::NAN), Vector::repeat(1.0)),
        Err(Error::NotFinite { name: "q_bounds" })
    ));
    assert!(lp
        .with_velocity(Velocity::FromPosition { filter: -1.0 })
        .is_err());
    assert!(lp.with_torque_limits(Vector::repeat(f64::INFINITY)).is_ok());
}
