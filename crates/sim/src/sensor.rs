//! Sensor models for sampled-data runs.
//!
//! Position: the true `q`, plus seeded Gaussian noise (std `noise_std`), then quantized to a
//! step of `quantization` (an encoder: `2 pi / 2^17` rad on the paper's test-rig).
//! Velocity: the sensor reports the true `q'`; with `Velocity::BackwardDifference` the loop
//! ignores it and differentiates the measured positions itself (the core's
//! `usde_core::control_loop::Velocity::FromPosition`: backward difference through a first-order
//! low-pass of time constant `velocity_filter`, exactly as a drive would).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use usde_core::signal::Measurement;
use usde_core::Vector;

/// How velocity is obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Velocity {
    /// The true velocity.
    Exact,
    /// Backward difference of measured positions, low-pass filtered with this constant \[s\].
    BackwardDifference {
        /// Time constant of the low-pass \[s\]; the test-rig: 0.002.
        filter: f64,
    },
}

/// Sensor parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    /// Position quantization step \[rad\], if any.
    pub quantization: Option<f64>,
    /// Standard deviation of the position noise \[rad\].
    pub noise_std: f64,
    /// Velocity source.
    pub velocity: Velocity,
    /// Seed of the noise.
    pub seed: u64,
    /// Whether the drive reports the torque it applied over the last period (the loop then
    /// feeds that to its estimator).
    pub applied_torque: bool,
}

impl SensorModel {
    /// A perfect sensor.
    pub const EXACT: SensorModel = SensorModel {
        quantization: None,
        noise_std: 0.0,
        velocity: Velocity::Exact,
        seed: 0,
        applied_torque: false,
    };
}

impl SensorModel {
    /// The loop's velocity source for this sensor.
    pub fn loop_velocity(&self) -> usde_core::control_loop::Velocity<f64> {
        match self.velocity {
            Velocity::Exact => usde_core::control_loop::Velocity::Measured,
            Velocity::BackwardDifference { filter } => {
                usde_core::control_loop::Velocity::FromPosition { filter }
            }
        }
    }
}

/// A sensor's state: its noise generator.
#[derive(Debug, Clone)]
pub struct Sensor {
    model: SensorModel,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
}

impl Sensor {
    /// A sensor.
    pub fn new(model: SensorModel) -> Self {
        Self {
            model,
            rng: ChaCha8Rng::seed_from_u64(model.seed),
            noise: Normal::new(0.0, model.noise_std.max(0.0)).expect("std is non-negative"),
        }
    }

    /// Measures the true state `(q, qd)`.
    pub fn measure<const N: usize>(&mut self, q: &Vector<N>, qd: &Vector<N>) -> Measurement<N> {
        let mut qm = *q;
        if self.model.noise_std > 0.0 {
            for x in qm.iter_mut() {
                *x += self.noise.sample(&mut self.rng);
            }
        }
        if let Some(step) = self.model.quantization {
            qm = qm.map(|x| (x / step).round() * step);
        }
        Measurement::new(qm, *qd)
    }
}
