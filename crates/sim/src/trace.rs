//! A recorded run as plain data: one column per signal and joint, one row per output sample.

use std::io::{self, Write};

use usde_core::estimator::Quantity;
use usde_core::Vector;

/// Every signal of a run, sampled at the output times. Columns are indexed `[joint][sample]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// Number of joints.
    pub joints: usize,
    /// Output times \[s\].
    pub t: Vec<f64>,
    /// True joint positions `q`.
    pub q: Vec<Vec<f64>>,
    /// True joint velocities `q'`.
    pub qd: Vec<Vec<f64>>,
    /// Desired positions `q_d`.
    pub q_ref: Vec<Vec<f64>>,
    /// Applied torque `tau`.
    pub tau: Vec<Vec<f64>>,
    /// The estimator's output (`eps_hat` or `d_hat`; zero for PD).
    pub estimate: Vec<Vec<f64>>,
    /// True lumped dynamics `eps = d - H` (eq. 4), from the plant.
    pub eps: Vec<Vec<f64>>,
    /// True disturbance `d`, from the plant.
    pub d: Vec<Vec<f64>>,
    /// True `H = -M' q' + C q' + G` (eq. 2), from the plant.
    pub h: Vec<Vec<f64>>,
    /// Reference velocity `q_d'`, per joint.
    pub qd_ref: Vec<Vec<f64>>,
    /// Reference acceleration `q_d''`, per joint.
    pub qdd_ref: Vec<Vec<f64>>,
}

/// One output sample, as the simulator produces it.
#[derive(Debug, Clone, Copy)]
pub struct Sample<const N: usize> {
    pub(crate) t: f64,
    pub(crate) q: Vector<N>,
    pub(crate) qd: Vector<N>,
    pub(crate) q_ref: Vector<N>,
    pub(crate) qd_ref: Vector<N>,
    pub(crate) qdd_ref: Vector<N>,
    pub(crate) tau: Vector<N>,
    pub(crate) estimate: Vector<N>,
    pub(crate) d: Vector<N>,
    pub(crate) h: Vector<N>,
}

impl Trace {
    /// An empty trace for `joints` joints with room for `capacity` samples.
    pub fn with_capacity(joints: usize, capacity: usize) -> Self {
        let col = || vec![Vec::with_capacity(capacity); joints];
        Self {
            joints,
            t: Vec::with_capacity(capacity),
            q: col(),
            qd: col(),
            q_ref: col(),
            tau: col(),
            estimate: col(),
            eps: col(),
            d: col(),
            h: col(),
            qd_ref: col(),
            qdd_ref: col(),
        }
    }

    pub(crate) fn push<const N: usize>(&mut self, s: &Sample<N>) {
        self.t.push(s.t);
        for j in 0..N {
            self.q[j].push(s.q[j]);
            self.qd[j].push(s.qd[j]);
            self.q_ref[j].push(s.q_ref[j]);
            self.tau[j].push(s.tau[j]);
            self.estimate[j].push(s.estimate[j]);
            self.d[j].push(s.d[j]);
            self.h[j].push(s.h[j]);
            self.eps[j].push(s.d[j] - s.h[j]);
            self.qd_ref[j].push(s.qd_ref[j]);
            self.qdd_ref[j].push(s.qdd_ref[j]);
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the trace has no sample.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Tracking error `e = q - q_d` of joint `j`.
    pub fn error(&self, j: usize) -> Vec<f64> {
        self.q[j]
            .iter()
            .zip(&self.q_ref[j])
            .map(|(q, r)| q - r)
            .collect()
    }

    /// The true quantity an estimator of kind `quantity` estimates, if any.
    pub fn truth(&self, quantity: Quantity) -> Option<&Vec<Vec<f64>>> {
        match quantity {
            Quantity::LumpedDynamics => Some(&self.eps),
            Quantity::Disturbance => Some(&self.d),
            Quantity::Nothing => None,
        }
    }

    /// The columns, named and ordered as in the CSV: `t, q1.., qd1.., q_ref1.., tau1..,
    /// estimate1.., eps1.., d1.., h1.., qd_ref1.., qdd_ref1..` (SI units).
    pub fn columns(&self) -> Vec<(String, &[f64])> {
        let groups: [(&str, &Vec<Vec<f64>>); 10] = [
            ("q", &self.q),
            ("qd", &self.qd),
            ("q_ref", &self.q_ref),
            ("tau", &self.tau),
            ("estimate", &self.estimate),
            ("eps", &self.eps),
            ("d", &self.d),
            ("h", &self.h),
            ("qd_ref", &self.qd_ref),
            ("qdd_ref", &self.qdd_ref),
        ];
        let mut out = vec![("t".to_string(), self.t.as_slice())];
        for (name, cols) in groups {
            for (j, col) in cols.iter().enumerate() {
                out.push((format!("{name}{}", j + 1), col.as_slice()));
            }
        }
        out
    }

    /// Writes the trace as CSV with a header row, the columns of [`Trace::columns`].
    pub fn write_csv<W: Write>(&self, mut w: W) -> io::Result<()> {
        let columns = self.columns();
        let names: Vec<&str> = columns.iter().map(|(n, _)| n.as_str()).collect();
        writeln!(w, "{}", names.join(","))?;
        for i in 0..self.len() {
            for (k, (_, col)) in columns.iter().enumerate() {
                if k > 0 {
                    write!(w, ",")?;
                }
                write!(w, "{}", col[i])?;
            }
            writeln!(w)?;
        }
        w.flush()
    }
}
