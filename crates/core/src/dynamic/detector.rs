//! [`DynDetector`]: the collision detector of [`crate::detect`] with the joint count known at
//! run time.

extern crate alloc;

use alloc::boxed::Box;

use super::{check_len, vector, MAX_DOF};
use crate::error::Error;
use crate::Vector;

/// One contact of a [`DynDetector`], with the joint count known at run time: the first
/// [`DynDetector::dof`] entries of `peak` and `external` are the joints'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynContact {
    /// First sample of the confirmed exceedance [s].
    pub onset: f64,
    /// When confirmed [s].
    pub detected: f64,
    /// First sample of the quiet spell that ended it (or the last sample, from `finish`) [s].
    pub end: f64,
    /// The last joint that exceeded (0-based): the contact is on its link or beyond.
    pub link: usize,
    /// Bit `j` set: joint `j` exceeded.
    pub joints: u32,
    /// Largest `|r_j|`.
    pub peak: [f64; MAX_DOF],
    /// The residual at the largest `|r_j| / b_j`: the estimated external torque.
    pub external: [f64; MAX_DOF],
    /// That sample's time [s].
    pub external_at: f64,
}

/// One sample's result of a [`DynDetector`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynDetection {
    /// A contact is under way after this sample.
    pub in_contact: bool,
    /// It was confirmed at this sample.
    pub started: bool,
    /// The contact that ended at this sample, if one did.
    pub ended: Option<DynContact>,
}

trait DetectorStep: Send + Sync {
    fn step(&mut self, t: f64, r: &[f64], qd: &[f64], tau: &[f64]) -> DynDetection;
    fn finish(&mut self) -> Option<DynContact>;
    fn reset(&mut self);
}

struct Detecting<const N: usize> {
    detector: crate::detect::Detector<N>,
    state: crate::detect::DetectorState<N>,
}

fn dyn_contact<const N: usize>(e: crate::detect::Event<N>) -> DynContact {
    let mut c = DynContact {
        onset: e.onset,
        detected: e.detected,
        end: e.end,
        link: e.link,
        joints: 0,
        peak: [0.0; MAX_DOF],
        external: [0.0; MAX_DOF],
        external_at: e.external_at,
    };
    for j in 0..N {
        c.joints |= u32::from(e.joints[j]) << j;
        c.peak[j] = e.peak[j];
        c.external[j] = e.external[j];
    }
    c
}

impl<const N: usize> DetectorStep for Detecting<N> {
    fn step(&mut self, t: f64, r: &[f64], qd: &[f64], tau: &[f64]) -> DynDetection {
        let v = |x: &[f64]| Vector::<N>::from_fn(|i, _| x[i]);
        let d = self
            .detector
            .step(&mut self.state, t, &v(r), &v(qd), &v(tau));
        DynDetection {
            in_contact: d.in_contact,
            started: d.started,
            ended: d.ended.map(dyn_contact),
        }
    }
    fn finish(&mut self) -> Option<DynContact> {
        self.detector.finish(&mut self.state).map(dyn_contact)
    }
    fn reset(&mut self) {
        self.state = self.detector.init_state();
    }
}

/// The collision detector ([`crate::detect::Detector`]) for a joint count known at run time
/// (bindings). Built once (this allocates); [`DynDetector::step`] allocates nothing.
pub struct DynDetector {
    dof: usize,
    inner: Box<dyn DetectorStep>,
}

impl core::fmt::Debug for DynDetector {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("DynDetector")
            .field("dof", &self.dof)
            .finish_non_exhaustive()
    }
}

impl DynDetector {
    /// A detector for `base.len()` joints: the band `base + velocity |q'| + torque |tau|`
    /// (`velocity`, `torque`: `None` for zero slopes), `min_duration` [s] and `release`.
    pub fn new(
        base: &[f64],
        velocity: Option<&[f64]>,
        torque: Option<&[f64]>,
        min_duration: f64,
        release: f64,
    ) -> Result<Self, Error> {
        fn make<const N: usize>(
            base: &[f64],
            velocity: Option<&[f64]>,
            torque: Option<&[f64]>,
            min_duration: f64,
            release: f64,
        ) -> Result<Box<dyn DetectorStep>, Error> {
            let slope = |name, s: Option<&[f64]>| match s {
                Some(s) => vector::<N>(name, s),
                None => Ok(Vector::zeros()),
            };
            let band = crate::detect::Band {
                base: vector::<N>("base", base)?,
                velocity: slope("velocity", velocity)?,
                torque: slope("torque", torque)?,
            };
            let detector = crate::detect::Detector::new(band, min_duration, release)?;
            Ok(Box::new(Detecting {
                state: detector.init_state(),
                detector,
            }))
        }
        let dof = base.len();
        let inner = crate::with_dof!(dof, N => make::<N>(base, velocity, torque, min_duration, release)?,
            return Err(Error::DimensionMismatch { name: "base", expected: MAX_DOF, got: dof }));
        Ok(Self { dof, inner })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// One sample: the residual `r`, the velocity `qd` and torque `tau` the band is scheduled
    /// on (`dof` values each), at time `t` [s].
    pub fn step(
        &mut self,
        t: f64,
        r: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<DynDetection, Error> {
        for (name, x) in [("r", r), ("qd", qd), ("tau", tau)] {
            check_len(name, x, self.dof)?;
        }
        Ok(self.inner.step(t, r, qd, tau))
    }

    /// The contact under way, ended at the last sample (the end of a log).
    pub fn finish(&mut self) -> Option<DynContact> {
        self.inner.finish()
    }

    /// Back to no contact (the parameters stay).
    pub fn reset(&mut self) {
        self.inner.reset();
    }
}
