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
    pub dq: Vec<Vec<f64>>,
    /// Desired positions `q_d`.
    pub q_d: Vec<Vec<f64>>,
    /// The controller's command `tau` (a drive with torque limits applies it clamped).
    pub tau: Vec<Vec<f64>>,
    /// The estimator's output (`eps_hat` or `d_hat`; zero for PD).
    pub estimate: Vec<Vec<f64>>,
    /// True lumped dynamics `eps = d - H` (eq. 4), from the plant.
    pub eps: Vec<Vec<f64>>,
    /// True disturbance `d`, from the plant, beyond the controllers' known friction (`d + f(q')`
    /// when their model has one).
    pub d: Vec<Vec<f64>>,
    /// True `H = -M' q' + C q' + G` (eq. 2), from the plant (plus the controllers' known
    /// friction `f(q')`, as `d`).
    pub h: Vec<Vec<f64>>,
    /// Reference velocity `q_d'`, per joint.
    pub dq_d: Vec<Vec<f64>>,
    /// Reference acceleration `q_d''`, per joint.
    pub ddq_d: Vec<Vec<f64>>,
    /// The positions the loop measured (the encoder's, quantized and noisy when sampled).
    pub q_meas: Vec<Vec<f64>>,
    /// The velocity the loop used (measured, or differentiated from the measured positions).
    pub qd_meas: Vec<Vec<f64>>,
    /// The torque the drive applied over the period that follows (the command within the
    /// drive's limits).
    pub tau_applied: Vec<Vec<f64>>,
}

/// One output sample, as the simulator produces it.
#[derive(Debug, Clone, Copy)]
pub struct Sample<const N: usize> {
    pub(crate) t: f64,
    pub(crate) q: Vector<N>,
    pub(crate) dq: Vector<N>,
    pub(crate) q_d: Vector<N>,
    pub(crate) dq_d: Vector<N>,
    pub(crate) ddq_d: Vector<N>,
    pub(crate) tau: Vector<N>,
    pub(crate) estimate: Vector<N>,
    pub(crate) d: Vector<N>,
    pub(crate) h: Vector<N>,
    pub(crate) q_meas: Vector<N>,
    pub(crate) qd_meas: Vector<N>,
    pub(crate) tau_applied: Vector<N>,
}

impl Trace {
    /// An empty trace for `joints` joints with room for `capacity` samples.
    pub fn with_capacity(joints: usize, capacity: usize) -> Self {
        let col = || crate::columns(joints, capacity);
        Self {
            joints,
            t: Vec::with_capacity(capacity),
            q: col(),
            dq: col(),
            q_d: col(),
            tau: col(),
            estimate: col(),
            eps: col(),
            d: col(),
            h: col(),
            dq_d: col(),
            ddq_d: col(),
            q_meas: col(),
            qd_meas: col(),
            tau_applied: col(),
        }
    }

    pub(crate) fn push<const N: usize>(&mut self, s: &Sample<N>) {
        self.t.push(s.t);
        for j in 0..N {
            self.q[j].push(s.q[j]);
            self.dq[j].push(s.dq[j]);
            self.q_d[j].push(s.q_d[j]);
            self.tau[j].push(s.tau[j]);
            self.estimate[j].push(s.estimate[j]);
            self.d[j].push(s.d[j]);
            self.h[j].push(s.h[j]);
            self.eps[j].push(s.d[j] - s.h[j]);
            self.dq_d[j].push(s.dq_d[j]);
            self.ddq_d[j].push(s.ddq_d[j]);
            self.q_meas[j].push(s.q_meas[j]);
            self.qd_meas[j].push(s.qd_meas[j]);
            self.tau_applied[j].push(s.tau_applied[j]);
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
            .zip(&self.q_d[j])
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

    /// The columns, named and ordered as in the CSV: `t, q1.., dq1.., q_d1.., tau1..,
    /// estimate1.., eps1.., d1.., h1.., dq_d1.., ddq_d1.., q_meas1.., qd_meas1..,
    /// tau_applied1..` (SI units).
    pub fn columns(&self) -> Vec<(String, &[f64])> {
        let groups: [(&str, &Vec<Vec<f64>>); 13] = [
            ("q", &self.q),
            ("dq", &self.dq),
            ("q_d", &self.q_d),
            ("tau", &self.tau),
            ("estimate", &self.estimate),
            ("eps", &self.eps),
            ("d", &self.d),
            ("h", &self.h),
            ("dq_d", &self.dq_d),
            ("ddq_d", &self.ddq_d),
            ("q_meas", &self.q_meas),
            ("qd_meas", &self.qd_meas),
            ("tau_applied", &self.tau_applied),
        ];
        let mut out = vec![("t".to_string(), self.t.as_slice())];
        for (name, cols) in groups {
            for (j, col) in cols.iter().enumerate() {
                out.push((format!("{name}{}", j + 1), col.as_slice()));
            }
        }
        out
    }

    /// The samples kept when writing a row every `every` seconds: the first sample at or after
    /// each multiple of `every` (to a millionth of `every`, so that float times on the grid
    /// count), and the last sample. `None` keeps every sample.
    pub fn rows(&self, every: Option<f64>) -> Vec<usize> {
        let Some(every) = every else {
            return (0..self.len()).collect();
        };
        let (Some(&t0), n) = (self.t.first(), self.len()) else {
            return Vec::new();
        };
        let mut rows = Vec::with_capacity(n);
        let mut next = t0;
        for (i, &t) in self.t.iter().enumerate() {
            if t >= next - 1e-6 * every {
                rows.push(i);
                // The next multiple of `every` after t, counted from the first sample.
                next = t0 + ((t - t0) / every + 1e-6).floor() * every + every;
            }
        }
        if rows.last() != Some(&(n - 1)) {
            rows.push(n - 1);
        }
        rows
    }

    /// Writes the trace as CSV with a header row, the columns of [`Trace::columns`], a row per
    /// sample of [`Trace::rows`]. Values are written in full (shortest round-trip), so a row
    /// reads back bit for bit.
    pub fn write_csv<W: Write>(&self, mut w: W, every: Option<f64>) -> io::Result<()> {
        let columns = self.columns();
        let names: Vec<&str> = columns.iter().map(|(n, _)| n.as_str()).collect();
        writeln!(w, "{}", names.join(","))?;
        for i in self.rows(every) {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn times(period: f64, n: usize) -> Trace {
        Trace {
            t: (0..n).map(|i| i as f64 * period).collect(),
            ..Trace::default()
        }
    }

    #[test]
    fn rows_keep_one_sample_per_period_and_the_last() {
        // 800 Hz samples, a row every 20 ms: every 16th sample, then the last.
        let tr = times(1.25e-3, 8001);
        let rows = tr.rows(Some(0.02));
        assert_eq!(rows.len(), 501);
        assert!(
            rows.iter().enumerate().all(|(k, &i)| i == 16 * k),
            "{rows:?}"
        );
        // A period that does not divide the row period: the first sample at or after each
        // multiple of 10 ms.
        let tr = times(3e-3, 11);
        assert_eq!(tr.rows(Some(0.01)), vec![0, 4, 7, 10]);
        // The last sample is kept even off the grid.
        let tr = times(1e-3, 26);
        assert_eq!(tr.rows(Some(0.01)), vec![0, 10, 20, 25]);
        // A row period below the sample period keeps every sample, and None too.
        assert_eq!(tr.rows(Some(1e-4)), (0..26).collect::<Vec<_>>());
        assert_eq!(tr.rows(None), (0..26).collect::<Vec<_>>());
        assert!(Trace::default().rows(Some(0.01)).is_empty());
    }

    #[test]
    fn a_decimated_csv_has_the_full_csvs_rows() {
        let mut tr = times(1e-3, 101);
        tr.joints = 1;
        tr.q = vec![tr.t.iter().map(|t| (7.0 * t).sin() / 3.0).collect()];
        for col in [
            &mut tr.dq,
            &mut tr.q_d,
            &mut tr.tau,
            &mut tr.estimate,
            &mut tr.eps,
            &mut tr.d,
            &mut tr.h,
            &mut tr.dq_d,
            &mut tr.ddq_d,
        ] {
            *col = tr.q.clone();
        }
        let text = |every| {
            let mut out = Vec::new();
            tr.write_csv(&mut out, every).unwrap();
            String::from_utf8(out).unwrap()
        };
        let full: Vec<String> = text(None).lines().map(String::from).collect();
        let some: Vec<String> = text(Some(0.025)).lines().map(String::from).collect();
        assert_eq!(full.len(), 102);
        assert_eq!(some[0], full[0]);
        assert!(full[0].starts_with("t,q1,dq1,q_d1,tau1,estimate1,eps1,d1,h1,dq_d1,ddq_d1"));
        let kept: Vec<&String> = [0, 25, 50, 75, 100].iter().map(|i| &full[i + 1]).collect();
        assert_eq!(some[1..].iter().collect::<Vec<_>>(), kept);
        // Full precision: every value reads back bit for bit.
        for (line, i) in some[1..].iter().zip([0, 25, 50, 75, 100]) {
            let q: f64 = line.split(',').nth(1).unwrap().parse().unwrap();
            assert_eq!(q.to_bits(), tr.q[0][i].to_bits());
        }
    }
}
