//! [`DynObserver`]: an estimator of any kind run alone on any [`DynArm`] (no controller), fed the
//! torque the drive applied: along a log, or beside a controller of the user's own.

extern crate alloc;

use alloc::boxed::Box;
use alloc::vec::Vec;

use super::controller::{options, Binder, Stepper, Tick};
use super::{check_len, with_arm, Config, DynArm};
use crate::compose::{Gains, Kind};
use crate::control_loop::Status;
use crate::error::Error;

/// A [`crate::control_loop::SampledLoop`] of `cfg.kind`'s estimator with
/// [`crate::controller::NoControl`], its residual on: the loop's sample checks, its measured
/// period and its velocity from position, and no feedback, so no gain, runaway limit or friction
/// check applies. Of [`Config`] it reads `kind`, `k`, `sigma`, `ndo_scheme`, `period`, the
/// bounds, `on_reject` and `velocity`. Built once (this allocates); [`DynObserver::step`] then
/// allocates nothing.
pub struct DynObserver {
    dof: usize,
    kind: Kind,
    inner: Box<dyn Stepper>,
    /// The zero reference and the unused torque, sized once.
    zeros: Vec<f64>,
    scratch: Vec<f64>,
}

impl core::fmt::Debug for DynObserver {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("DynObserver")
            .field("dof", &self.dof)
            .field("kind", &self.kind)
            .finish_non_exhaustive()
    }
}

impl DynObserver {
    /// The estimator of `cfg.kind` on `arm` (copied into it), every parameter it reads checked.
    pub fn new(arm: &DynArm, cfg: &Config) -> Result<Self, Error> {
        let inner = with_arm!(arm, m, N => {
            let gains = Gains::<N>::estimators(cfg.k, cfg.sigma, cfg.ndo_scheme)?;
            let binder = Binder { model: *m, options: options::<N>(cfg)?, alone: true };
            cfg.kind.compose(&gains, binder)
        });
        let dof = arm.dof();
        Ok(Self {
            dof,
            kind: cfg.kind,
            inner,
            zeros: alloc::vec![0.0; dof],
            scratch: alloc::vec![0.0; dof],
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The estimator kind.
    pub fn kind(&self) -> Kind {
        self.kind
    }

    /// One tick: the sample `q`, `qd` (ignored when velocity comes from position), `dt` since
    /// the last one, and the torque the drive applied over that interval. Every slice has
    /// [`DynObserver::dof`] entries (else `Err(DimensionMismatch)`, and nothing changes).
    pub fn step(
        &mut self,
        q: &[f64],
        qd: &[f64],
        dt: f64,
        tau_applied: &[f64],
    ) -> Result<Status, Error> {
        let n = self.dof;
        check_len("q", q, n)?;
        check_len("qd", qd, n)?;
        check_len("tau_applied", tau_applied, n)?;
        let z = &self.zeros;
        let tick = Tick {
            q,
            qd,
            dt,
            tau_applied: Some(tau_applied),
            q_d: z,
            qd_d: z,
            qdd_d: z,
        };
        Ok(self.inner.step(&tick, &mut self.scratch))
    }

    /// The last good estimate (`eps_hat` or `d_hat`) into `out` (`dof` entries).
    pub fn estimate(&self, out: &mut [f64]) -> Result<(), Error> {
        check_len("estimate", out, self.dof)?;
        self.inner.estimate(out);
        Ok(())
    }

    /// The last good external-torque residual into `out` (`dof` entries), as
    /// [`super::DynController::residual`].
    pub fn residual(&self, out: &mut [f64]) -> Result<(), Error> {
        check_len("residual", out, self.dof)?;
        self.inner.residual(out);
        Ok(())
    }

    /// Back to the state before the first tick.
    pub fn reset(&mut self) {
        self.inner.reset();
    }
}
