//! The per-sample step of every estimator and controller allocates nothing: a counting global
//! allocator (this test binary's own, counting per thread) sees zero allocations across thousands of ticks of each of
//! the five estimator + controller pairs, sampled and continuous.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use usde_core::control_loop::OnRunaway;
use usde_core::prelude::*;

mod common;
use common::two_link_chain;

struct Counting;

thread_local! {
    /// Allocations made by this thread (tests run on threads of their own).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn measurement(n: usize) -> (Measurement<2>, Reference<2>) {
    let t = n as f64 * 1e-3;
    (
        Measurement::new(
            Vector::<2>::new(t.sin(), 0.5 * t.cos()),
            Vector::<2>::new(t.cos(), -0.5 * t.sin()),
        ),
        Reference {
            q: Vector::<2>::new(t.sin(), t.sin()),
            qd: Vector::<2>::new(t.cos(), t.cos()),
            qdd: Vector::<2>::new(-t.sin(), -t.sin()),
        },
    )
}

#[test]
fn chain_dynamics_calls_do_not_allocate() {
    use nalgebra::{Isometry3, Matrix3, Vector3};
    use usde_core::model::{Chain, JointKind, Link};
    let link = |i: usize| Link {
        kind: if i % 3 == 2 {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        },
        origin: Isometry3::new(
            Vector3::new(0.1, 0.0, 0.3),
            Vector3::new(0.3, -0.2, 0.1 * i as f64),
        ),
        axis: Vector3::z_axis(),
        mass: 1.0 + i as f64,
        com: Vector3::new(0.05, 0.02, 0.1),
        inertia: Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.01)),
    };
    let chain = Chain::<7>::new(core::array::from_fn(link), Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let q = Vector::<7>::from_fn(|i, _| 0.1 * i as f64);
    let qd = Vector::<7>::from_fn(|i, _| 0.3 - 0.05 * i as f64);
    let mut sink = 0.0;
    let n = count(|| {
        for _ in 0..200 {
            sink += chain.crba(&q)[(0, 0)];
            sink += chain.coriolis(&q, &qd)[(1, 2)];
            sink += chain.mass_matrix_dot(&q, &qd)[(3, 3)];
            sink += chain.gravity(&q)[2];
            sink += chain.rnea(&q, &qd, &qd)[4];
            sink += chain.mass_and_bias(&q, &qd).1[5];
            let mut data = chain.data();
            chain.update(&mut data, &q, &qd, Needs::ALL);
            sink +=
                chain.passivity_torque(&data, &qd, &q)[1] + chain.inertia_torque(&data, &q, &qd)[2];
            sink += chain.h(&q, &qd)[6];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "{n} allocations in chain dynamics calls");
    // The tool wrench per tick: the point's Jacobian and the damped least squares.
    use usde_core::wrench::{Damping, Frame, Wrench};
    let tare = nalgebra::Vector6::zeros();
    let n = count(|| {
        for i in 0..500 {
            let jac = chain.point_jacobian(&q, 6, &Vector3::new(0.0, 0.0, 0.1 + 1e-4 * i as f64));
            let w = Wrench::of(&jac, &qd, &Damping::default(), Frame::Link, &tare).unwrap();
            sink += w.force[0] + w.singular_values[5];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "{n} allocations in the wrench estimate");

    // A run-time controller with a wrench sensor on: every tick steps the loop, then the
    // sensor on its residual (the warm-started estimate), and the wrench is the stateless one.
    use usde_core::compose::Kind;
    use usde_core::dynamic::{Config, DynArm, DynController, DynWrench, Point};
    let arm = DynArm::chain(chain.links(), [0.0, 0.0, -9.81]).unwrap();
    let mut ctl = DynController::new(&arm, &Config::new(Kind::Gmo, 7, 1e-3)).unwrap();
    let at = Point::on_body(6, [0.0, 0.0, 0.1]);
    let sensor = DynWrench::new(&arm, at, Damping::default(), Frame::World).unwrap();
    ctl.set_wrench(Some(sensor)).unwrap();
    let zeros = [0.0; 7];
    let (mut tau, mut residual) = ([0.0; 7], [0.0; 7]);
    let mut worst: f64 = 0.0;
    let n = count(|| {
        for i in 0..2000 {
            let t = i as f64 * 1e-3;
            let q: [f64; 7] = core::array::from_fn(|j| 0.2 * j as f64 + 0.3 * t.sin());
            let qd: [f64; 7] = core::array::from_fn(|_| 0.3 * t.cos());
            let status = ctl.step(&q, &qd, 1e-3, None, &q, &zeros, &zeros, &mut tau);
            assert_eq!(status, Ok(usde_core::control_loop::Status::Ok));
            ctl.residual(&mut residual).unwrap();
            let tracked = *ctl.wrench().unwrap().last().unwrap();
            let plain = arm
                .wrench(
                    &q,
                    &at,
                    &residual,
                    &Damping::default(),
                    Frame::World,
                    &[0.0; 6],
                )
                .unwrap();
            let d = (tracked.as_vector() - plain.as_vector()).amax()
                / plain.as_vector().amax().max(1.0);
            worst = if d.is_nan() {
                f64::INFINITY
            } else {
                worst.max(d)
            };
        }
    });
    assert_eq!(
        n, 0,
        "{n} allocations in a controller's tick with its wrench sensor"
    );
    assert!(
        worst < 1e-9,
        "the tracked wrench is {worst:e} (relative) off the stateless one"
    );
}

/// Allocations made by `f`.
fn count(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

fn check<E: Estimator<2>, C: Controller<2>>(name: &str, e: E, c: C) {
    check_on(name, &Scara::paper(), e, c);
}

/// Counts the allocations of 5000 ticks: sampled (with a jittered period, the drive's applied
/// torque every other tick, torque limits, bounds, velocity from position, and a bad sample
/// every 100 ticks) and continuous.
fn check_on<R: RobotModel<2>, E: Estimator<2>, C: Controller<2>>(name: &str, arm: &R, e: E, c: C) {
    let sampled = SampledLoop::new(e.clone(), c.clone(), 1.25e-3)
        .unwrap()
        .with_torque_limits(Vector::repeat(20.0))
        .unwrap()
        .with_bounds(Vector::repeat(10.0), Vector::repeat(50.0))
        .unwrap();
    let differentiating = sampled
        .clone()
        .with_velocity(Velocity::FromPosition { filter: 0.002 })
        .unwrap();
    // Run away at the first tick (an error limit no sample meets), then brake every tick.
    let braking = SampledLoop::with_options(
        sampled.estimator().clone(),
        sampled.controller().clone(),
        sampled
            .options()
            .with_runaway_limits(Vector::repeat(1e-12), Vector::repeat(f64::INFINITY))
            .unwrap()
            .with_on_runaway(OnRunaway::Damp(Vector::repeat(2.0)))
            .unwrap(),
    );
    let continuous = ContinuousLoop::new(e, c);
    let (y0, _) = measurement(0);
    let mut state3 = braking.init_state(&arm);
    let mut stopped = 0;
    let mut state = sampled.init_state(&arm);
    let mut state2 = differentiating.init_state(&arm);
    let mut data = arm.data();
    let mut cstate = continuous.init_state(&arm, &y0);
    let mut sink = 0.0;
    let mut rejected = 0;
    let n = count(|| {
        for i in 0..5000 {
            let (y, r) = measurement(i);
            let dt = 1.25e-3 * (1.0 + 0.2 * ((i % 7) as f64 / 3.0 - 1.0));
            let mut input = Input::measured(&y, dt);
            if i % 2 == 1 {
                input = input.with_applied(state.memory.tau * 0.9);
            }
            if i % 100 == 99 {
                input.q[1] = f64::NAN;
            }
            let out = sampled.step(&arm, &mut state, &input, &r);
            let out2 = differentiating.step(&arm, &mut state2, &input, &r);
            let out3 = braking.step(&arm, &mut state3, &input, &r);
            stopped += usize::from(matches!(out3.status, Status::Runaway { .. }));
            sink += out3.tau[0];
            rejected += usize::from(!out.status.is_ok()) + usize::from(!out2.status.is_ok());
            let cout = continuous.output(&arm, &mut data, &cstate, &y, &r);
            let rate = continuous.derivative(&data, &cstate, &cout.tau);
            cstate = cstate.add_scaled(1e-4, &rate);
            sink += out.tau[0] + out2.tau[1] + cout.estimate[1];
        }
    });
    assert_eq!(
        rejected, 100,
        "{name}: the bad samples were not all rejected"
    );
    assert_eq!(stopped, 5000, "{name}: the runaway did not latch");
    assert!(sink.is_finite());
    assert_eq!(n, 0, "{name}: {n} allocations in 5000 ticks");
}

#[test]
fn every_pair_steps_without_allocating() {
    let k = Matrix::<2>::identity() * 5.0;
    let eta = Matrix::<2>::identity();
    let mude_control = MudeControl::new(k, eta).unwrap();
    check("pd", NoEstimator, mude_control);
    check("ndo (exponential)", Ndo::new(50.0).unwrap(), mude_control);
    check(
        "ndo (forward Euler)",
        Ndo::new(50.0).unwrap().with_scheme(NdoScheme::ForwardEuler),
        mude_control,
    );
    check(
        "usde",
        Usde::new(0.01).unwrap(),
        UsdeControl::new(k, eta).unwrap(),
    );
    check("mude", Mude::new(0.01).unwrap(), mude_control);
    check(
        "gmo",
        Gmo::<2>::with_filter_constant(0.01).unwrap(),
        mude_control,
    );
    // On a URDF-style chain (the dynamics a URDF arm runs on).
    let chain = two_link_chain();
    check_on(
        "usde on a chain",
        &chain,
        Usde::new(0.01).unwrap(),
        UsdeControl::new(k, eta).unwrap(),
    );
    check_on(
        "mude on a chain",
        &chain,
        Mude::new(0.01).unwrap(),
        mude_control,
    );
    check_on(
        "ndo on a chain",
        &chain,
        Ndo::new(50.0).unwrap(),
        mude_control,
    );
    check_on(
        "gmo on a chain",
        &chain,
        Gmo::<2>::with_filter_constant(0.01).unwrap(),
        mude_control,
    );
    // In f32, on the SCARA.
    let (k32, eta32) = (
        Matrix::<2, f32>::identity() * 5.0,
        Matrix::<2, f32>::identity(),
    );
    let lp = SampledLoop::new(
        Usde::new(0.01_f32).unwrap(),
        UsdeControl::new(k32, eta32).unwrap(),
        1e-3_f32,
    )
    .unwrap();
    let arm = Scara::<f32>::paper();
    let mut state = lp.init_state(&arm);
    let n = count(|| {
        for i in 0..1000 {
            let t = i as f32 * 1e-3;
            let input = Input::new(
                Vector::<2, f32>::repeat(t.sin()),
                Vector::repeat(t.cos()),
                1e-3,
            );
            let _ = lp.step(&arm, &mut state, &input, &Reference::hold(Vector::zeros()));
        }
    });
    assert_eq!(n, 0, "f32: {n} allocations");
    // The counter works: a Vec allocates.
    assert!(count(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
}

/// Bounded time: no step contains a loop whose length depends on the data except the NDO's
/// scaling and squaring, which is capped at 64 squarings. On adversarial samples (NaN, infinite,
/// huge), every pair's step still returns, without panicking, and without allocating.
#[test]
fn steps_return_on_non_finite_and_huge_samples() {
    fn run<E: Estimator<2>, C: Controller<2>>(e: E, c: C) {
        let arm = Scara::paper();
        let lp = SampledLoop::new(e, c, 1.25e-3).unwrap();
        let mut state = lp.init_state(&arm);
        let r = Reference::hold(Vector::zeros());
        let mut statuses = [Status::Ok; 6];
        let n = count(|| {
            for (i, x) in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e300, -1e300, 0.0]
                .into_iter()
                .enumerate()
            {
                let input = Input::new(Vector::<2>::new(x, 0.3), Vector::<2>::new(-x, x), x);
                statuses[i] = lp.step(&arm, &mut state, &input, &r).status;
            }
        });
        assert_eq!(n, 0);
        // NaN and infinite periods, a huge state that overflows, a zero period: all rejected.
        assert!(statuses.iter().all(|s| !s.is_ok()), "{statuses:?}");
    }
    let k = Matrix::<2>::identity() * 5.0;
    let eta = Matrix::<2>::identity();
    let mc = MudeControl::new(k, eta).unwrap();
    run(NoEstimator, mc);
    run(Ndo::new(50.0).unwrap(), mc);
    run(
        Ndo::new(50.0).unwrap().with_scheme(NdoScheme::ForwardEuler),
        mc,
    );
    run(Usde::new(0.01).unwrap(), UsdeControl::new(k, eta).unwrap());
    run(Mude::new(0.01).unwrap(), mc);
    run(Gmo::<2>::with_filter_constant(0.01).unwrap(), mc);
    // The exponential's loop is capped even for an infinite or NaN norm: these calls return.
    let _ = usde_core::linalg::expm(&Matrix::<2>::from_element(f64::INFINITY));
    let _ = usde_core::linalg::expm(&Matrix::<2>::from_element(f64::NAN));
}

#[test]
fn the_collision_detector_steps_without_allocating() {
    use usde_core::detect::{Band, Detector};
    let band = Band {
        base: Vector::<7>::repeat(2.0),
        velocity: Vector::<7>::repeat(0.5),
        torque: Vector::<7>::repeat(0.05),
    };
    let detector = Detector::new(band, 3e-3, 0.6).unwrap();
    let mut state = detector.init_state();
    let mut events = 0;
    let n = count(|| {
        for i in 0..20_000 {
            let t = i as f64 * 1e-3;
            // Contacts come and go, with a NaN now and then.
            let bump = if (t * 3.0).sin() > 0.7 { 6.0 } else { 0.1 };
            let r = Vector::<7>::from_fn(|j, _| {
                if i % 997 == 0 {
                    f64::NAN
                } else {
                    bump * (j as f64 * 0.3).cos()
                }
            });
            let d = detector.step(
                &mut state,
                t,
                &r,
                &Vector::repeat(t.cos()),
                &Vector::repeat(3.0),
            );
            events += usize::from(d.ended.is_some());
        }
    });
    assert!(events > 5, "{events}");
    assert_eq!(n, 0, "the detector allocated {n} times");
}
