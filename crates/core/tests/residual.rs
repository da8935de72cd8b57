//! The external-torque residual of every kind ([`Estimator::residual`]), per tick in the loop:
//! along a known motion whose torque is chosen so that the disturbance `d` is a constant, each
//! estimator of `d` and the USDE's `eps_hat + H_f` come back to `d`; the USDE exactly, since
//! over each interval `eps_bar = d - H_bar` with `H_bar` the mean of the interval's ends, which is
//! what its `H_f` filters. An estimator that returned its raw estimate (the USDE's `eps_hat`) or
//! filtered `H` with a wrong pole fails. Every check goes through [`err`] (NaN fails).

use usde_core::compose::{Compose, Gains, Kind};
use usde_core::control_loop::{Input, LoopOptions, SampledLoop};
use usde_core::controller::{Controller, NoControl};
use usde_core::estimator::{Estimator, Quantity};
use usde_core::model::{RobotModel, Scara};
use usde_core::signal::Reference;
use usde_core::Vector;

fn err<const N: usize>(v: Vector<N>) -> f64 {
    if v.iter().all(|x| x.is_finite()) {
        v.amax()
    } else {
        f64::INFINITY
    }
}

/// A smooth motion from rest.
fn motion(t: f64) -> (Vector<2>, Vector<2>) {
    let q = Vector::<2>::new(0.2 + 0.8 * (1.0 - (1.3 * t).cos()), 0.6 * (0.7 * t).cos());
    let qd = Vector::<2>::new(0.8 * 1.3 * (1.3 * t).sin(), -0.6 * 0.7 * (0.7 * t).sin());
    (q, qd)
}

const D: [f64; 2] = [1.5, -0.7];

/// Steps `kind`'s estimator alone (with [`NoControl`], the residual on) along the motion,
/// sampled at `periods`, with the held torque of each interval chosen so that
/// `(F[n] - F[n-1]) / h = tau_bar + d - (H[n] + H[n-1]) / 2`; returns the residual and the
/// estimate after the last tick, and whether every tick's residual was given.
struct Run<'a> {
    periods: &'a [f64],
}

impl Compose<2, f64> for Run<'_> {
    type Output = (Vector<2>, Vector<2>, bool);
    fn pair<E: Estimator<2> + 'static, C: Controller<2> + 'static>(
        self,
        estimator: E,
        _: C,
    ) -> Self::Output {
        let arm = Scara::paper();
        let options = LoopOptions::new(self.periods[0])
            .unwrap()
            .with_residual(true);
        let ctl = SampledLoop::with_options(estimator, NoControl, options);
        let mut state = ctl.init_state(&arm);
        let d = Vector::<2>::from_column_slice(&D);
        let (mut t, mut out, mut every) = (0.0, (Vector::zeros(), Vector::zeros()), true);
        let mut applied = Vector::<2>::zeros();
        for (n, &dt) in self.periods.iter().enumerate() {
            // Sample n at t; the interval before it is periods[n] long (the first: nominal).
            if n > 0 {
                t += dt;
            }
            let (q, qd) = motion(t);
            let input = Input::new(q, qd, dt).with_applied(applied);
            let o = ctl.step(&arm, &mut state, &input, &Reference::hold(q));
            every &= o.residual.is_some() && o.status.is_ok();
            out = (o.residual.unwrap_or(Vector::repeat(f64::NAN)), o.estimate);
            // The torque held over the next interval.
            if let Some(&next) = self.periods.get(n + 1) {
                let (q1, qd1) = motion(t + next);
                let h_mean = (arm.h(&q, &qd) + arm.h(&q1, &qd1)) * 0.5;
                applied = (arm.momentum(&q1, &qd1) - arm.momentum(&q, &qd)) / next + h_mean - d;
            }
        }
        (out.0, out.1, every)
    }
}

fn periods(n: usize, jitter: bool) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if jitter {
                1e-3 * (1.0 + 0.2 * ((i * 7919) % 13) as f64 / 13.0 - 0.1)
            } else {
                1e-3
            }
        })
        .collect()
}

#[test]
fn every_kind_s_residual_recovers_a_constant_external_torque() {
    let gains = Gains::<2>::for_model(&Scara::paper()).unwrap();
    let d = Vector::<2>::from_column_slice(&D);
    for jitter in [false, true] {
        let periods = periods(1500, jitter);
        for kind in Kind::ALL {
            let (residual, estimate, every) = kind.compose(&gains, Run { periods: &periods });
            assert!(every, "{kind}: a tick gave no residual");
            match kind.quantity() {
                Quantity::Nothing => assert_eq!(err(residual), 0.0, "{kind}"),
                Quantity::Disturbance => {
                    // Their residual is their estimate; the MUDE's and the GMO's carry the
                    // bias H_bar - H[n-1] of an unheld H, the NDO's its frozen L.
                    assert_eq!(residual, estimate, "{kind}");
                    assert!(
                        err(residual - d) < 2e-2,
                        "{kind} jitter {jitter}: {residual:?}"
                    );
                }
                Quantity::LumpedDynamics => {
                    // The USDE exactly; eps_hat alone is d - H_f (the SCARA is horizontal, so
                    // H is the Coriolis term only, 0.03 N m here).
                    assert!(
                        err(residual - d) < 1e-9,
                        "{kind} jitter {jitter}: {residual:?}"
                    );
                    assert!(err(estimate - d) > 1e-2, "{kind}: {estimate:?}");
                }
            }
        }
    }
}

/// The residual is off unless asked for, and then the loop reads no more of the model.
#[test]
fn the_residual_is_given_only_when_asked_for() {
    struct Off;
    impl Compose<2, f64> for Off {
        type Output = bool;
        fn pair<E: Estimator<2> + 'static, C: Controller<2> + 'static>(self, e: E, c: C) -> bool {
            let arm = Scara::paper();
            let ctl = SampledLoop::new(e, c, 1e-3).unwrap();
            let mut state = ctl.init_state(&arm);
            let q = Vector::<2>::new(0.3, 0.2);
            let o = ctl.step(
                &arm,
                &mut state,
                &Input::new(q, Vector::zeros(), 1e-3),
                &Reference::hold(q),
            );
            o.residual.is_none() && state.memory.residual == Vector::<2>::zeros()
        }
    }
    for kind in Kind::ALL {
        assert!(
            kind.compose(&Gains::<2>::for_model(&Scara::paper()).unwrap(), Off),
            "{kind}"
        );
    }
}
