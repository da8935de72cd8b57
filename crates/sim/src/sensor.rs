//! Sensor models for sampled-data runs.
//!
//! Position: the true `q`, plus seeded Gaussian noise (std `noise_std`), then quantized to a
//! step of `quantization` (an encoder: `2 pi / 2^17` rad on the paper's test-rig).
//! Velocity: either exact, or the backward difference of the measured positions through a
//! first-order low-pass of time constant `velocity_filter`, discretized exactly:
//! `v[n] = a v[n-1] + (1 - a) (q_m[n] - q_m[n-1]) / Ts`, `a = exp(-Ts / velocity_filter)`
//! (the first difference is taken as zero: the arm starts at rest).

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
}

impl SensorModel {
    /// A perfect sensor.
    pub const EXACT: SensorModel = SensorModel {
        quantization: None,
        noise_std: 0.0,
        velocity: Velocity::Exact,
        seed: 0,
    };
}

/// A sensor's state: its noise generator and the last measured position and velocity.
#[derive(Debug, Clone)]
pub struct Sensor<const N: usize> {
    model: SensorModel,
    ts: f64,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    last: Option<(Vector<N>, Vector<N>)>,
}

impl<const N: usize> Sensor<N> {
    /// A sensor sampled every `ts` seconds.
    pub fn new(model: SensorModel, ts: f64) -> Self {
        Self {
            model,
            ts,
            rng: ChaCha8Rng::seed_from_u64(model.seed),
            noise: Normal::new(0.0, model.noise_std.max(0.0)).expect("std is non-negative"),
            last: None,
        }
    }

    /// Measures the true state `(q, qd)`.
    pub fn measure(&mut self, q: &Vector<N>, qd: &Vector<N>) -> Measurement<N> {
        let mut qm = *q;
        if self.model.noise_std > 0.0 {
            for x in qm.iter_mut() {
                *x += self.noise.sample(&mut self.rng);
            }
        }
        if let Some(step) = self.model.quantization {
            qm = qm.map(|x| (x / step).round() * step);
        }
        let vm = match self.model.velocity {
            Velocity::Exact => *qd,
            Velocity::BackwardDifference { filter } => match self.last {
                None => Vector::zeros(),
                Some((q_prev, v_prev)) => {
                    let a = (-self.ts / filter).exp();
                    v_prev * a + (qm - q_prev) / self.ts * (1.0 - a)
                }
            },
        };
        self.last = Some((qm, vm));
        Measurement::new(qm, vm)
    }
}
