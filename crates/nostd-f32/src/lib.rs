//! CI only. `usde-core` is generic over the scalar, and generic code is compiled only where it
//! is used; this `#![no_std]` library uses every estimator and controller pair (composed by
//! `Kind::compose`, so a new kind is built here without a line changed), on the SCARA
//! and on a serial chain, in `f32`, so that `cargo build -p usde-nostd-f32 --release` proves
//! the `f32` code paths build without `std` (as on a microcontroller with a single-precision
//! FPU). An rlib needs no panic handler, so this builds on the stable toolchain's host target.
#![no_std]
#![forbid(unsafe_code)]

use usde_core::compose::{Compose, Gains, Kind};
use usde_core::control_loop::{Input, LoopOutput, SampledLoop};
use usde_core::controller::Controller;
use usde_core::error::Error;
use usde_core::estimator::Estimator;
use usde_core::model::{Chain, RobotModel, Scara};
use usde_core::signal::Reference;
use usde_core::Vector;

/// Runs the pair it is handed over `inputs` (a first tick at rest, then each input).
struct Ticks<'a, const N: usize, R> {
    model: &'a R,
    inputs: &'a [Input<N, f32>],
    r: &'a Reference<N, f32>,
}

impl<const N: usize, R: RobotModel<N, f32>> Compose<N, f32> for Ticks<'_, N, R> {
    type Output = Result<LoopOutput<N, f32>, Error>;

    fn pair<E: Estimator<N, f32> + 'static, C: Controller<N, f32> + 'static>(
        self,
        e: E,
        c: C,
    ) -> Self::Output {
        let lp = SampledLoop::new(e, c, 1e-3_f32)?;
        let mut state = lp.init_state(self.model);
        let mut out = lp.step(
            self.model,
            &mut state,
            &Input::new(Vector::zeros(), Vector::zeros(), 1e-3),
            self.r,
        );
        for input in self.inputs {
            out = lp.step(self.model, &mut state, input, self.r);
        }
        Ok(out)
    }
}

/// Every kind's pair, composed as the bindings compose it ([`Kind::compose`]), in the order of
/// [`Kind::ALL`].
fn all_pairs<const N: usize, R: RobotModel<N, f32>>(
    model: &R,
    inputs: &[Input<N, f32>],
    r: &Reference<N, f32>,
) -> Result<[LoopOutput<N, f32>; Kind::ALL.len()], Error> {
    let gains = Gains::<N, f32>::for_model(model)?;
    let mut out = [None; Kind::ALL.len()];
    for (slot, kind) in out.iter_mut().zip(Kind::ALL) {
        *slot = Some(kind.compose(&gains, Ticks { model, inputs, r })?);
    }
    Ok(out.map(|o| o.unwrap_or_else(|| unreachable!("every slot is filled"))))
}

/// Every pair on the paper's SCARA in `f32`, over `inputs`.
pub fn scara(
    inputs: &[Input<2, f32>],
    r: &Reference<2, f32>,
) -> Result<[LoopOutput<2, f32>; Kind::ALL.len()], Error> {
    all_pairs(&Scara::<f32>::paper(), inputs, r)
}

/// Every pair on a 7-joint chain in `f32`, over `inputs`.
pub fn chain(
    model: &Chain<7, f32>,
    inputs: &[Input<7, f32>],
    r: &Reference<7, f32>,
) -> Result<[LoopOutput<7, f32>; Kind::ALL.len()], Error> {
    all_pairs(model, inputs, r)
}
