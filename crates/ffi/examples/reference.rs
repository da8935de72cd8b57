//! The Rust loop on the inputs of `examples/c/scara_loop.c` (`reference scara`) and of
//! `examples/cpp/ros2_like_controller.cpp` (`reference urdf ARM.urdf`), printing the same lines,
//! so that .ci/run can compare the C and C++ programs' torques (and the C++ controller's wrench
//! state interfaces) with it bit for bit. It uses `usde_core::control_loop::SampledLoop` and
//! `usde_core::wrench` directly, not the C ABI.

use usde_core::prelude::*;

/// The inputs both C programs compute: a jittering period and a smooth motion (each program
/// then corrupts one position at tick 1500).
fn input<const N: usize>(n: usize, t: &mut f64) -> Input<N> {
    let dt = if n == 0 {
        1e-3
    } else {
        1e-3 + 1e-4 * ((n * 7) % 5) as f64 - 2e-4
    };
    *t += dt;
    let t = *t;
    let mut q = Vector::<N>::zeros();
    let mut qd = Vector::<N>::zeros();
    q[0] = 0.4 * t - 0.05 * t * t;
    qd[0] = 0.4 - 0.1 * t;
    if N > 1 {
        q[1] = 0.3 * t * t - 0.2 * t;
        qd[1] = 0.6 * t - 0.2;
    }
    Input::new(q, qd, dt)
}

/// The reference both C programs follow: the same motion, 0.01 rad ahead.
fn reference<const N: usize>(i: &Input<N>) -> Reference<N> {
    let mut r = Reference {
        q: i.q.map(|x| x + 0.01),
        qd: i.qd,
        qdd: Vector::zeros(),
    };
    r.qdd[0] = -0.1;
    if N > 1 {
        r.qdd[1] = 0.6;
    }
    r
}

fn code(s: Status) -> i32 {
    match s {
        Status::Ok => 0,
        Status::NotFinite { .. } => 1,
        Status::OutOfBounds { .. } => 2,
        Status::BadPeriod => 3,
        Status::NonFiniteOutput => 4,
        Status::Runaway { .. } => 5,
    }
}

/// IEEE 754 bits in hex, one word per value.
fn bits<'a>(values: impl Iterator<Item = &'a f64>) -> String {
    let words: Vec<String> = values.map(|x| format!("{:016x}", x.to_bits())).collect();
    words.join(" ")
}

/// One line per tick: the tick, each torque's IEEE 754 bits in hex, the status code (what the
/// C programs print, so that equal lines mean equal torques bit for bit), then the bits of
/// `extra` (the C++ controller's wrench state interfaces).
fn print<const N: usize>(n: usize, out: &LoopOutput<N>, extra: &[f64]) {
    let tail = if extra.is_empty() {
        String::new()
    } else {
        format!(" {}", bits(extra.iter()))
    };
    println!("{n} {} {}{tail}", bits(out.tau.iter()), code(out.status));
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (k, eta) = (Matrix::<2>::identity() * 5.0, Matrix::<2>::identity());
    let mut t = 0.0;
    match args.get(1).map(String::as_str) {
        Some("scara") => {
            let arm = Scara::paper();
            let lp = SampledLoop::new(Usde::new(0.02)?, UsdeControl::new(k, eta)?, 1e-3)?
                .with_torque_limits(Vector::repeat(12.0))?
                .with_bounds(Vector::repeat(3.2), Vector::repeat(f64::INFINITY))?;
            let mut state = lp.init_state(&arm);
            let mut tau = Vector::<2>::zeros();
            for n in 0..3000 {
                let mut i = input::<2>(n, &mut t);
                let r = reference(&i);
                if n % 3 == 2 {
                    i = i.with_applied(tau * 0.5);
                }
                if n == 1500 {
                    i.q[1] = f64::NAN;
                }
                let out = lp.step(&arm, &mut state, &i, &r);
                tau = out.tau;
                print(n, &out, &[]);
            }
        }
        Some("urdf") => {
            let path = args.get(2).ok_or("usage: reference urdf ARM.urdf")?;
            let urdf = usde_urdf::UrdfArm::from_file(std::path::Path::new(path))?;
            let arm = urdf.chain::<2>(nalgebra::Vector3::new(0.0, 0.0, -9.81))?;
            // The residual on, as the C ABI's controllers have it (the wrench is read from it).
            let options = usde_core::control_loop::LoopOptions::new(1e-3)?
                .with_torque_limits(Vector::<2>::new(50.0, 30.0))?
                .with_residual(true);
            let lp =
                SampledLoop::with_options(Mude::new(0.02)?, MudeControl::new(k, eta)?, options);
            let mut state = lp.init_state(&arm);
            // The C++ controller's force/torque state interfaces: the wrench at the tip from
            // each good tick's residual, warm-started, in the world's axes.
            let tip = urdf.point_at(None, [0.0; 3])?;
            let offset = nalgebra::Vector3::from(tip.offset);
            let mut warm = usde_core::wrench::WarmStart::default();
            let mut wrench = [0.0; 6];
            for n in 0..3000 {
                let mut i = input::<2>(n, &mut t);
                let r = reference(&i);
                if n == 1500 {
                    i.q[0] = f64::NAN;
                }
                let out = lp.step(&arm, &mut state, &i, &r);
                if out.status == Status::Ok {
                    let jac = arm.point_jacobian(&i.q, tip.body, &offset);
                    let w = usde_core::wrench::Wrench::tracked(
                        &jac,
                        &state.memory.residual,
                        &Default::default(),
                        usde_core::wrench::Frame::World,
                        &nalgebra::Vector6::zeros(),
                        &mut warm,
                    )
                    .ok_or("the wrench did not converge")?;
                    wrench = w.as_vector().into();
                }
                print(n, &out, &wrench);
            }
        }
        _ => return Err("usage: reference scara | reference urdf ARM.urdf".into()),
    }
    Ok(())
}
