//! CI only. `usde-core` is generic over the scalar, and generic code is compiled only where it
//! is used; this `#![no_std]` library uses every estimator and controller pair, on the SCARA
//! and on a serial chain, in `f32`, so that `cargo build -p usde-nostd-f32 --release` proves
//! the `f32` code paths build without `std` (as on a microcontroller with a single-precision
//! FPU). An rlib needs no panic handler, so this builds on the stable toolchain's host target.
#![no_std]
#![forbid(unsafe_code)]

use usde_core::control_loop::{Input, LoopOutput, SampledLoop};
use usde_core::controller::{Controller, MudeControl, UsdeControl};
use usde_core::error::Error;
use usde_core::estimator::{Estimator, Gmo, Mude, Ndo, NoEstimator, Usde};
use usde_core::model::{Chain, RobotModel, Scara};
use usde_core::signal::Reference;
use usde_core::{Matrix, Vector};

fn ticks<const N: usize, R: RobotModel<N, f32>, E: Estimator<N, f32>, C: Controller<N, f32>>(
    model: &R,
    e: E,
    c: C,
    inputs: &[Input<N, f32>],
    r: &Reference<N, f32>,
) -> Result<LoopOutput<N, f32>, Error> {
    let lp = SampledLoop::new(e, c, 1e-3_f32)?;
    let mut state = lp.init_state(model);
    let mut out = lp.step(
        model,
        &mut state,
        &Input::new(Vector::zeros(), Vector::zeros(), 1e-3),
        r,
    );
    for input in inputs {
        out = lp.step(model, &mut state, input, r);
    }
    Ok(out)
}

fn all_pairs<const N: usize, R: RobotModel<N, f32>>(
    model: &R,
    inputs: &[Input<N, f32>],
    r: &Reference<N, f32>,
) -> Result<[LoopOutput<N, f32>; 5], Error> {
    let (k, eta) = (
        Matrix::<N, f32>::identity() * 5.0,
        Matrix::<N, f32>::identity(),
    );
    let mc = MudeControl::new(k, eta)?;
    Ok([
        ticks(
            model,
            Usde::new(0.02_f32)?,
            UsdeControl::new(k, eta)?,
            inputs,
            r,
        )?,
        ticks(model, Mude::new(0.02_f32)?, mc, inputs, r)?,
        ticks(
            model,
            Gmo::<N, f32>::with_filter_constant(0.02)?,
            mc,
            inputs,
            r,
        )?,
        ticks(model, Ndo::new(50.0_f32)?, mc, inputs, r)?,
        ticks(model, NoEstimator, mc, inputs, r)?,
    ])
}

/// The five pairs on the paper's SCARA in `f32`, over `inputs`.
pub fn scara(
    inputs: &[Input<2, f32>],
    r: &Reference<2, f32>,
) -> Result<[LoopOutput<2, f32>; 5], Error> {
    all_pairs(&Scara::<f32>::paper(), inputs, r)
}

/// The five pairs on a 7-joint chain in `f32`, over `inputs`.
pub fn chain(
    model: &Chain<7, f32>,
    inputs: &[Input<7, f32>],
    r: &Reference<7, f32>,
) -> Result<[LoopOutput<7, f32>; 5], Error> {
    all_pairs(model, inputs, r)
}
