//! Collision detection along a log, with thresholds calibrated from a contact-free one.
//!
//! The detector is core's ([`usde_core::detect::Detector`], the one a drive runs per tick); here
//! it runs over a whole residual (an estimator's `d_hat` along a log, see [`crate::offline`]) with
//! the joint count known at run time, and its band comes from one of three schemes:
//!
//! * **static**: per-joint thresholds given (libfranka's 20, 20, 18, 18, 16, 14, 12 N m);
//! * **calibrated**: from a contact-free log, `margin` times the largest `|r_i|` there;
//! * **scheduled**: from a contact-free log, a band `b_i = base_i + velocity_i |q'_i| +
//!   torque_i |tau_i|` that covers every sample of it: the least-squares fit of `|r_i|` on
//!   `1, |q'_i|, |tau_i|` (a slope that comes out negative is dropped and the rest refitted),
//!   lifted by the largest amount any sample lies above the fit, then times `margin`. Model error
//!   grows with speed and load, so the band is narrow at rest and wide in fast motion.
//!
//! The samples before `settle` seconds (the estimator's start-up transient) are left out of the
//! calibration, as [`crate::metrics`] leaves them out of the estimation error.

use usde_core::detect::{Band, Detector};
use usde_core::dynamic::{Config, DynArm};
use usde_core::Vector;

use crate::log::{Log, LogError};

/// The default release level: a contact ends below this fraction of the band. Above `1/1.5`, the
/// most the default calibration margin lets contact-free motion reach.
pub const RELEASE: f64 = 0.8;

/// A warning when a calibrated band's `margin` and the `release` level would hold contacts on:
/// contact-free motion reaches `1/margin` of the band, so a contact whose end needs every
/// residual below `release` of it (`release <= 1/margin`) may last until the arm stops.
pub fn release_warning(margin: f64, release: f64) -> Option<String> {
    (release * margin <= 1.0).then(|| {
        format!(
            "release {release} is at most 1/margin = {:.3}: contact-free motion reaches that much \
             of the band, so a contact may not end until the arm is still; choose a release above it",
            1.0 / margin
        )
    })
}

/// A band per joint, sized at run time ([`Band`]'s fields).
#[derive(Debug, Clone, PartialEq)]
pub struct BandValues {
    /// Threshold at rest per joint [N m or N].
    pub base: Vec<f64>,
    /// Growth with `|q'|` per joint.
    pub velocity: Vec<f64>,
    /// Growth with `|tau|` per joint.
    pub torque: Vec<f64>,
}

impl BandValues {
    /// Static thresholds.
    pub fn fixed(base: Vec<f64>) -> Self {
        let n = base.len();
        Self {
            base,
            velocity: vec![0.0; n],
            torque: vec![0.0; n],
        }
    }

    fn band<const N: usize>(&self) -> Band<N> {
        let v = |x: &[f64]| Vector::<N>::from_fn(|i, _| x[i]);
        Band {
            base: v(&self.base),
            velocity: v(&self.velocity),
            torque: v(&self.torque),
        }
    }
}

/// How a band is calibrated from a contact-free log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Calibration {
    /// `margin` times the largest `|r_i|`.
    Extreme,
    /// A band on `|q'|` and `|tau|` covering every sample, times `margin`.
    Scheduled,
}

/// One contact, as [`usde_core::detect::Event`] with the joint count known at run time.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// First sample of the confirmed exceedance \[s\].
    pub onset: f64,
    /// When confirmed \[s\].
    pub detected: f64,
    /// First sample of the quiet spell that ended it, or the log's last \[s\].
    pub end: f64,
    /// Which joints exceeded.
    pub joints: Vec<bool>,
    /// The last of them (0-based): the contact is on its link or beyond.
    pub link: usize,
    /// Largest `|r_i|` per joint.
    pub peak: Vec<f64>,
    /// The residual at the largest `|r_i| / b_i`: the estimated external torque.
    pub external: Vec<f64>,
    /// That sample's time \[s\].
    pub external_at: f64,
}

/// What a detection along a log found.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The contacts, in time order.
    pub contacts: Vec<Contact>,
    /// `band[j][i]`: joint `j`'s band at row `i`.
    pub band: Vec<Vec<f64>>,
    /// Whether a contact was under way after row `i`.
    pub in_contact: Vec<bool>,
}

/// Joint-major signals along a log: `x[j][i]` is joint `j` at row `i`.
pub type Signals<'a> = &'a [Vec<f64>];

/// Runs the detector with `band`, `min_duration` \[s\] and `release` over the residual `r` along
/// the times `t`, the band scheduled on `qd` and `tau`.
pub fn detect(
    band: &BandValues,
    min_duration: f64,
    release: f64,
    t: &[f64],
    r: Signals,
    qd: Signals,
    tau: Signals,
) -> Result<Found, String> {
    let n = r.len();
    check_shapes(
        n,
        &[
            ("band", band.base.len()),
            ("q'", qd.len()),
            ("tau", tau.len()),
        ],
    )?;
    for (name, v) in [("velocity", &band.velocity), ("torque", &band.torque)] {
        if v.len() != n {
            return Err(format!(
                "the band's {name} has {} entries, the arm {n} joints",
                v.len()
            ));
        }
    }
    usde_core::with_dof!(n, N => {
        let detector = Detector::<N>::new(band.band::<N>(), min_duration, release)
            .map_err(|e| e.to_string())?;
        run::<N>(&detector, t, [r, qd, tau])
    }, Err(format!("{n} joints; 1 to {} are supported", usde_core::dof::MAX_DOF)))
}

fn check_shapes(n: usize, others: &[(&str, usize)]) -> Result<(), String> {
    for (name, len) in others {
        if *len != n {
            return Err(format!("{name} has {len} joints, the residual {n}"));
        }
    }
    Ok(())
}

/// The detector along the times `t` over the residual, `q'` and `tau`.
fn run<const N: usize>(
    detector: &Detector<N>,
    t: &[f64],
    [r, qd, tau]: [Signals; 3],
) -> Result<Found, String> {
    for (name, x) in [("residual", r), ("q'", qd), ("tau", tau)] {
        if let Some(j) = x.iter().position(|c| c.len() != t.len()) {
            return Err(format!(
                "joint {}'s {name} has {} rows, the log {}",
                j + 1,
                x[j].len(),
                t.len()
            ));
        }
    }
    let at = |x: Signals, i: usize| Vector::<N>::from_fn(|j, _| x[j][i]);
    let mut state = detector.init_state();
    let mut found = Found {
        contacts: Vec::new(),
        band: crate::columns(N, t.len()),
        in_contact: Vec::with_capacity(t.len()),
    };
    let contact = |e: usde_core::detect::Event<N>| Contact {
        onset: e.onset,
        detected: e.detected,
        end: e.end,
        joints: e.joints.to_vec(),
        link: e.link,
        peak: e.peak.as_slice().to_vec(),
        external: e.external.as_slice().to_vec(),
        external_at: e.external_at,
    };
    for (i, &ti) in t.iter().enumerate() {
        let d = detector.step(&mut state, ti, &at(r, i), &at(qd, i), &at(tau, i));
        for j in 0..N {
            found.band[j].push(d.band[j]);
        }
        found.in_contact.push(d.in_contact);
        found.contacts.extend(d.ended.map(contact));
    }
    found
        .contacts
        .extend(detector.finish(&mut state).map(contact));
    Ok(found)
}

/// The fewest samples a contact-free log calibrates a band on (after its settling).
const MIN_CALIBRATION_SAMPLES: usize = 10;

/// The error of a contact-free log `name` with `rows` samples after `settle` s.
fn too_few(name: &str, rows: usize, settle: f64) -> String {
    format!("{name} has {rows} samples after its first {settle} s: too few to calibrate")
}

/// A band calibrated from the residual `r` of a contact-free log (the samples from `settle`
/// seconds on), with `margin` (> 0; 1.2 is 20 % above what the log reached).
pub fn calibrate(
    how: Calibration,
    margin: f64,
    settle: f64,
    t: &[f64],
    r: Signals,
    qd: Signals,
    tau: Signals,
) -> Result<BandValues, String> {
    if !(margin.is_finite() && margin > 0.0) {
        return Err(format!("margin = {margin}: must be finite and positive"));
    }
    let n = r.len();
    check_shapes(n, &[("q'", qd.len()), ("tau", tau.len())])?;
    let rows: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= t[0] + settle).collect();
    if rows.len() < MIN_CALIBRATION_SAMPLES {
        return Err(too_few("the contact-free log", rows.len(), settle));
    }
    let mut band = BandValues::fixed(vec![0.0; n]);
    for j in 0..n {
        let a: Vec<f64> = rows.iter().map(|&i| r[j][i].abs()).collect();
        if let Some(k) = a.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "joint {}'s residual is not finite at t = {} s of the contact-free log",
                j + 1,
                t[rows[k]]
            ));
        }
        let extreme = a.iter().fold(0.0f64, |m, x| m.max(*x));
        let (base, slopes) = match how {
            Calibration::Extreme => (extreme, [0.0, 0.0]),
            Calibration::Scheduled => {
                let v: Vec<f64> = rows.iter().map(|&i| qd[j][i].abs()).collect();
                let f: Vec<f64> = rows.iter().map(|&i| tau[j][i].abs()).collect();
                envelope(&a, &v, &f)
            }
        };
        // A positive threshold at rest even for a joint the log never loaded.
        let floor = (1e-6 * extreme).max(1e-9);
        band.base[j] = margin * base.max(floor);
        band.velocity[j] = margin * slopes[0];
        band.torque[j] = margin * slopes[1];
    }
    Ok(band)
}

/// The least-squares fit `a ~ c0 + c1 v + c2 f` with `c1, c2 >= 0` (a negative slope is
/// dropped and the rest refitted), lifted to cover every sample: `(c0 + lift, [c1, c2])`.
fn envelope(a: &[f64], v: &[f64], f: &[f64]) -> (f64, [f64; 2]) {
    let mut used = [true, true];
    loop {
        let columns: Vec<&[f64]> = [v, f]
            .iter()
            .zip(used)
            .filter(|(_, u)| *u)
            .map(|(c, _)| *c)
            .collect();
        let k = columns.len() + 1;
        // Normal equations, columns scaled by their largest value for conditioning.
        let scale: Vec<f64> = std::iter::once(1.0)
            .chain(
                columns
                    .iter()
                    .map(|c| c.iter().fold(0.0f64, |m, x| m.max(*x)).max(1e-300)),
            )
            .collect();
        let x = |i: usize, c: usize| {
            if c == 0 {
                1.0
            } else {
                columns[c - 1][i] / scale[c]
            }
        };
        let mut ata = nalgebra::DMatrix::<f64>::zeros(k, k);
        let mut atb = nalgebra::DVector::<f64>::zeros(k);
        for (i, ai) in a.iter().enumerate() {
            for r in 0..k {
                atb[r] += x(i, r) * ai;
                for c in 0..k {
                    ata[(r, c)] += x(i, r) * x(i, c);
                }
            }
        }
        let solved = ata.clone().cholesky().map(|ch| ch.solve(&atb));
        let coef: Vec<f64> = match solved {
            Some(s) => (0..k).map(|c| s[c] / scale[c]).collect(),
            // A column that never varies (the joint never moved): drop every slope.
            None if k > 1 => {
                used = [false, false];
                continue;
            }
            None => vec![a.iter().sum::<f64>() / a.len() as f64],
        };
        let mut slopes = [0.0, 0.0];
        let mut c = 1;
        let mut negative = None;
        for (s, u) in used.iter().enumerate() {
            if *u {
                if coef[c] < 0.0 {
                    negative = Some(s);
                }
                slopes[s] = coef[c];
                c += 1;
            }
        }
        if let Some(s) = negative {
            used[s] = false;
            continue;
        }
        let lift = (0..a.len())
            .map(|i| a[i] - (coef[0] + slopes[0] * v[i] + slopes[1] * f[i]))
            .fold(f64::NEG_INFINITY, f64::max);
        return (coef[0] + lift, slopes);
    }
}

/// A log's residual, and the velocity and torque its band is scheduled on (joint-major).
#[derive(Debug, Clone, PartialEq)]
pub struct Residual {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// The estimator's output after each row.
    pub r: Vec<Vec<f64>>,
    /// The log's velocity, or the central differences of its positions if it has none.
    pub qd: Vec<Vec<f64>>,
    /// The torque applied from each row.
    pub tau: Vec<Vec<f64>>,
}

impl Residual {
    /// The residual of `config`'s estimator along `log` ([`crate::offline::estimate`], core's
    /// [`usde_core::estimator::Estimator::residual`], the same per tick as on a drive): the
    /// `d_hat` of the MUDE, GMO or NDO, or, for the USDE, its estimate of the external torque
    /// `eps_hat + H_f`, with `H_f` the model's `H` through the USDE's own filter (6).
    pub fn of(arm: &DynArm, config: &Config, log: &Log) -> Result<Self, LogError> {
        Ok(Self {
            r: crate::offline::residual(arm, config, log)?,
            t: log.t.clone(),
            qd: log.velocities(),
            tau: log.tau.clone(),
        })
    }

    /// [`Residual::of`] taking the log: its time, velocity and torque are moved in, not copied
    /// (a long log costs its own size once); its positions are given back.
    pub fn of_log(
        arm: &DynArm,
        config: &Config,
        mut log: Log,
    ) -> Result<(Self, Vec<Vec<f64>>), LogError> {
        let r = crate::offline::residual(arm, config, &log)?;
        let qd = match log.qd.take() {
            Some(qd) => qd,
            None => log.velocities(),
        };
        let residual = Self {
            t: log.t,
            r,
            qd,
            tau: log.tau,
        };
        Ok((residual, log.q))
    }

    /// [`Residual::settled`] in place: the rows before `settle` dropped, nothing copied.
    pub fn into_settled(mut self, settle: f64) -> Self {
        let t0 = self.t.first().copied().unwrap_or(0.0);
        let from = self.t.partition_point(|&t| t < t0 + settle);
        self.t.drain(..from);
        for c in self.r.iter_mut().chain(&mut self.qd).chain(&mut self.tau) {
            c.drain(..from);
        }
        self
    }

    /// The rows from `settle` seconds after the first on (the estimator's start-up left out).
    pub fn settled(&self, settle: f64) -> Self {
        let t0 = self.t.first().copied().unwrap_or(0.0);
        let from = self.t.partition_point(|&t| t < t0 + settle);
        let cut = |v: &[Vec<f64>]| v.iter().map(|c| c[from..].to_vec()).collect();
        Self {
            t: self.t[from..].to_vec(),
            r: cut(&self.r),
            qd: cut(&self.qd),
            tau: cut(&self.tau),
        }
    }

    /// Several contact-free logs (experiments) calibrated as one: each one's rows from `settle`
    /// seconds after its own first, one after the other (the band then covers every experiment;
    /// a later log's start-up is left out as the first's is). A later log's times are shifted
    /// to follow the earlier ones' by its own first step, so that the whole is calibrated with
    /// no further settling.
    /// Each experiment is named for the error of one with too few samples after `settle`.
    pub fn experiments(logs: &[(&str, &Residual)], settle: f64) -> Result<Self, String> {
        let mut all = Self {
            t: Vec::new(),
            r: Vec::new(),
            qd: Vec::new(),
            tau: Vec::new(),
        };
        for (name, log) in logs {
            let part = log.settled(settle);
            if part.t.len() < MIN_CALIBRATION_SAMPLES {
                return Err(too_few(name, part.t.len(), settle));
            }
            let shift = match (all.t.last(), part.t.first()) {
                (Some(&end), Some(&first)) => {
                    let step = part.t.get(1).map_or(0.0, |&second| second - first);
                    end + step - first
                }
                _ => 0.0,
            };
            all.t.extend(part.t.iter().map(|t| t + shift));
            for (into, from) in [
                (&mut all.r, part.r),
                (&mut all.qd, part.qd),
                (&mut all.tau, part.tau),
            ] {
                into.resize(from.len().max(into.len()), Vec::new());
                for (c, f) in into.iter_mut().zip(from) {
                    c.extend(f);
                }
            }
        }
        Ok(all)
    }

    /// [`calibrate`] on this contact-free residual.
    pub fn calibrate(
        &self,
        how: Calibration,
        margin: f64,
        settle: f64,
    ) -> Result<BandValues, String> {
        calibrate(how, margin, settle, &self.t, &self.r, &self.qd, &self.tau)
    }

    /// [`detect`] along this residual.
    pub fn detect(
        &self,
        band: &BandValues,
        min_duration: f64,
        release: f64,
    ) -> Result<Found, String> {
        detect(
            band,
            min_duration,
            release,
            &self.t,
            &self.r,
            &self.qd,
            &self.tau,
        )
    }
}
