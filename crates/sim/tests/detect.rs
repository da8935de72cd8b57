//! Thresholds calibrated from a contact-free residual, and detection along a log.

// Joint-major signals side by side, indexed together.
#![allow(clippy::needless_range_loop)]

use usde_sim::detect::{calibrate, detect, BandValues, Calibration};

/// A contact-free residual of model error `0.4 + 1.5 |q'|` plus a wobble, on two joints, with
/// `|tau|` along and a start-up transient of 50 N m in the first 0.2 s.
/// Time, residual, velocity and torque.
type Signals = (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Vec<f64>>);

fn free() -> Signals {
    let t: Vec<f64> = (0..5000).map(|i| i as f64 * 1e-3).collect();
    let qd: Vec<Vec<f64>> = (0..2)
        .map(|j| {
            t.iter()
                .map(|t| 2.0 * (t * (1.0 + j as f64)).sin())
                .collect()
        })
        .collect();
    let tau: Vec<Vec<f64>> = (0..2)
        .map(|j| {
            t.iter()
                .map(|t| 10.0 * (0.7 * t + j as f64).cos())
                .collect()
        })
        .collect();
    let r = (0..2)
        .map(|j| {
            t.iter()
                .enumerate()
                .map(|(i, t)| {
                    let wobble = 0.1 * (37.0 * t).sin();
                    let start = if *t < 0.2 { 50.0 } else { 0.0 };
                    (0.4 + 1.5 * qd[j][i].abs() + wobble) * if i % 2 == 0 { 1.0 } else { -1.0 }
                        + start
                })
                .collect()
        })
        .collect();
    (t, r, qd, tau)
}

#[test]
fn an_extreme_calibration_is_the_margin_over_the_largest_residual_after_settling() {
    let (t, r, qd, tau) = free();
    let band = calibrate(Calibration::Extreme, 1.25, 0.5, &t, &r, &qd, &tau).unwrap();
    for j in 0..2 {
        let max = (500..t.len()).map(|i| r[j][i].abs()).fold(0.0f64, f64::max);
        assert!((band.base[j] - 1.25 * max).abs() < 1e-12, "{band:?}");
        assert_eq!((band.velocity[j], band.torque[j]), (0.0, 0.0));
    }
    // No false alarm on the log it was calibrated on (after settling), with any margin >= 1.
    let found = detect(&band, 0.0, 0.5, &t[500..], &cut(&r), &cut(&qd), &cut(&tau)).unwrap();
    assert!(found.contacts.is_empty());
}

fn cut(x: &[Vec<f64>]) -> Vec<Vec<f64>> {
    x.iter().map(|c| c[500..].to_vec()).collect()
}

#[test]
fn a_scheduled_band_follows_the_velocity_and_covers_every_sample() {
    let (t, r, qd, tau) = free();
    let band = calibrate(Calibration::Scheduled, 1.0, 0.5, &t, &r, &qd, &tau).unwrap();
    for j in 0..2 {
        // The trend is 1.5 |q'|; the wobble is not in |tau|, so that slope is small or dropped.
        assert!((band.velocity[j] - 1.5).abs() < 0.05, "{band:?}");
        assert!(band.torque[j] >= 0.0 && band.torque[j] < 0.01, "{band:?}");
        for i in 500..t.len() {
            let b =
                band.base[j] + band.velocity[j] * qd[j][i].abs() + band.torque[j] * tau[j][i].abs();
            assert!(r[j][i].abs() <= b * (1.0 + 1e-12), "joint {j} row {i}");
        }
        // Much narrower at rest than the extreme scheme's single number.
        assert!(band.base[j] < 0.7, "{band:?}");
    }
    // A 2 N m contact while the joint moves slowly is seen by the scheduled band, not by the
    // extreme one (both with a 30 % margin, from 0.5 s on).
    let scheduled = calibrate(Calibration::Scheduled, 1.3, 0.5, &t, &r, &qd, &tau).unwrap();
    let extreme = calibrate(Calibration::Extreme, 1.3, 0.5, &t, &r, &qd, &tau).unwrap();
    let mut hit = r.clone();
    for i in 3000..3100 {
        hit[1][i] += 2.0 * hit[1][i].signum();
    }
    assert!((3000..3100).any(|i| qd[1][i].abs() < 0.3));
    let (t, hit, qd, tau) = (&t[500..], cut(&hit), cut(&qd), cut(&tau));
    let s = detect(&scheduled, 2e-3, 0.8, t, &hit, &qd, &tau).unwrap();
    let e = detect(&extreme, 2e-3, 0.8, t, &hit, &qd, &tau).unwrap();
    assert!(e.contacts.is_empty(), "{:?}", e.contacts);
    assert!(!s.contacts.is_empty(), "{:?}", s.contacts);
    for c in &s.contacts {
        assert!(
            c.link == 1 && c.joints == [false, true] && c.onset >= 3.0 && c.end <= 3.1,
            "{c:?}"
        );
    }
}

#[test]
fn a_negative_slope_is_dropped() {
    let t: Vec<f64> = (0..2000).map(|i| i as f64 * 1e-3).collect();
    let tau = vec![t
        .iter()
        .map(|t| 5.0 + 5.0 * (3.0 * t).sin())
        .collect::<Vec<f64>>()];
    let qd = vec![vec![0.0; t.len()]];
    // Residual falling with |tau|: a band shrinking under load would be wrong.
    let r = vec![tau[0].iter().map(|f| 3.0 - 0.2 * f).collect::<Vec<f64>>()];
    let band = calibrate(Calibration::Scheduled, 1.0, 0.0, &t, &r, &qd, &tau).unwrap();
    assert_eq!((band.velocity[0], band.torque[0]), (0.0, 0.0), "{band:?}");
    assert!((band.base[0] - 3.0).abs() < 1e-6, "{band:?}");
}

#[test]
fn bad_inputs_are_named() {
    let (t, r, qd, tau) = free();
    let err = |e: Result<BandValues, String>| e.unwrap_err();
    assert!(err(calibrate(Calibration::Extreme, 0.0, 0.5, &t, &r, &qd, &tau)).contains("margin"));
    assert!(err(calibrate(
        Calibration::Extreme,
        1.2,
        10.0,
        &t,
        &r,
        &qd,
        &tau
    ))
    .contains("too few"));
    let mut nan = r.clone();
    nan[1][1000] = f64::NAN;
    assert!(err(calibrate(
        Calibration::Extreme,
        1.2,
        0.5,
        &t,
        &nan,
        &qd,
        &tau
    ))
    .contains("joint 2's residual is not finite at t = 1"));
    let band = BandValues::fixed(vec![1.0, 1.0, 1.0]);
    assert!(detect(&band, 0.0, 0.5, &t, &r, &qd, &tau)
        .unwrap_err()
        .contains("band has 3 joints"));
    let band = BandValues::fixed(vec![1.0, -1.0]);
    assert!(detect(&band, 0.0, 0.5, &t, &r, &qd, &tau)
        .unwrap_err()
        .contains("`band.base`"));
}

/// A log of the vertical 2R arm with known friction (`<dynamics>`) tracing
/// `q_j = 0.5 sin(2 t + j)` at 10 kHz under an external torque `d(t)`: each row's torque is the
/// one that realizes the motion over the interval from it (its midpoint's
/// `M q'' + C q' + G + f - d`).
fn known_motion(d: impl Fn(f64) -> [f64; 2]) -> (usde_core::dynamic::DynArm, usde_sim::log::Log) {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("models/vertical-2r.urdf"))
        .unwrap()
        .replace(
            "</joint>",
            "<dynamics damping=\"0.4\" friction=\"0.3\"/></joint>",
        );
    let arm = usde_urdf::UrdfArm::from_urdf("vertical-2r", &text)
        .unwrap()
        .dyn_arm(nalgebra::Vector3::new(0.0, 0.0, -9.81))
        .unwrap();
    let h = 1e-4;
    let rows = 8000;
    let at = |t: f64| {
        let q: Vec<f64> = (0..2).map(|j| 0.5 * (2.0 * t + j as f64).sin()).collect();
        let qd: Vec<f64> = (0..2).map(|j| (2.0 * t + j as f64).cos()).collect();
        let qdd: Vec<f64> = (0..2).map(|j| -2.0 * (2.0 * t + j as f64).sin()).collect();
        (q, qd, qdd)
    };
    let mut log = usde_sim::log::Log {
        t: Vec::new(),
        q: vec![Vec::new(); 2],
        qd: Some(vec![Vec::new(); 2]),
        tau: vec![Vec::new(); 2],
        lines: Vec::new(),
        row: "line",
    };
    let (mut m, mut c, mut g, mut inv, mut f) = ([0.0; 4], [0.0; 4], [0.0; 2], [0.0; 2], [0.0; 2]);
    for i in 0..rows {
        let t = i as f64 * h;
        let (q, qd, _) = at(t);
        let (qm, qdm, qddm) = at(t + h / 2.0);
        arm.dynamics(&qm, &qdm, &qddm, &mut m, &mut c, &mut g, &mut inv)
            .unwrap();
        arm.friction(&qdm, &mut f).unwrap();
        let d = d(t + h / 2.0);
        log.t.push(t);
        log.lines.push(i + 2);
        for j in 0..2 {
            log.q[j].push(q[j]);
            log.qd.as_mut().unwrap()[j].push(qd[j]);
            log.tau[j].push(inv[j] + f[j] - d[j]);
        }
    }
    (arm, log)
}

/// The residuals of the GMO, MUDE and USDE along [`known_motion`] under a constant `d`.
fn residuals_on_a_known_motion(
    d: [f64; 2],
    velocity: usde_core::control_loop::Velocity,
) -> Vec<(usde_core::compose::Kind, Vec<Vec<f64>>)> {
    use usde_core::compose::Kind;
    use usde_core::dynamic::Config;
    let (arm, mut log) = known_motion(|_| d);
    if velocity != usde_core::control_loop::Velocity::Measured {
        log.qd = None;
    }
    [Kind::Gmo, Kind::Mude, Kind::Usde]
        .into_iter()
        .map(|kind| {
            let config = Config {
                k: 0.02,
                velocity,
                ..Config::new(kind, 2, 1e-4)
            };
            let r = usde_sim::detect::Residual::of(&arm, &config, &log).unwrap();
            (kind, r.r)
        })
        .collect()
}

/// A drive's detection is the log's, tick for tick and bit for bit, for every kind: the
/// controller's residual per tick (`DynController::residual`, its own command discarded: the
/// log's torque is what the drive applied) into the per-tick `DynDetector`, against
/// `usde detect`'s path along the same rows (`Residual::of`, the estimator alone, then the
/// detector over the log). Two pushes of 4 N m on the elbow make contacts to compare.
#[test]
fn a_drive_s_detection_is_the_log_s_bit_for_bit_for_every_kind() {
    use usde_core::compose::Kind;
    use usde_core::dynamic::{Config, DynController, DynDetector};
    use usde_sim::detect::{BandValues, Residual};
    let push = |t: f64| {
        let on = (0.25..0.32).contains(&t) || (0.55..0.6).contains(&t);
        [0.0, if on { 4.0 } else { 0.0 }]
    };
    let (arm, log) = known_motion(push);
    let band = BandValues::fixed(vec![1.0, 1.0]);
    for kind in Kind::ALL {
        let config = Config {
            k: 0.02,
            error_limits: Some(vec![f64::INFINITY; 2]),
            velocity_limits: Some(vec![f64::INFINITY; 2]),
            ..Config::new(kind, 2, 1e-4)
        };
        // The log's way.
        let residual = Residual::of(&arm, &config, &log).unwrap();
        let found = residual.detect(&band, 3e-3, 0.8).unwrap();
        // The drive's way, at the log's nominal period.
        let period = usde_sim::offline::estimate(&arm, &config, &log)
            .unwrap()
            .period;
        let mut drive = DynController::new(
            &arm,
            &Config {
                period,
                ..config.clone()
            },
        )
        .unwrap();
        let mut detector = DynDetector::new(&band.base, None, None, 3e-3, 0.8).unwrap();
        let (mut tau, mut r, mut contacts) = ([0.0; 2], [0.0; 2], Vec::new());
        for i in 0..log.len() {
            let row = |x: &[Vec<f64>]| [x[0][i], x[1][i]];
            let (q, qd) = (row(&log.q), row(log.qd.as_ref().unwrap()));
            // The first tick's interval is the nominal period, the log's median interval.
            let dt = if i == 0 {
                period
            } else {
                log.t[i] - log.t[i - 1]
            };
            let applied = if i == 0 {
                [0.0; 2]
            } else {
                [log.tau[0][i - 1], log.tau[1][i - 1]]
            };
            let status = drive
                .step(
                    &q,
                    &qd,
                    dt,
                    Some(&applied),
                    &q,
                    &[0.0; 2],
                    &[0.0; 2],
                    &mut tau,
                )
                .unwrap();
            assert!(status.is_ok(), "{kind} row {i}: {status}");
            drive.residual(&mut r).unwrap();
            for j in 0..2 {
                assert_eq!(
                    r[j].to_bits(),
                    residual.r[j][i].to_bits(),
                    "{kind} row {i} joint {j}: {} against {}",
                    r[j],
                    residual.r[j][i]
                );
            }
            let d = detector.step(log.t[i], &r, &qd, &row(&log.tau)).unwrap();
            assert_eq!(d.in_contact, found.in_contact[i], "{kind} row {i}");
            contacts.extend(d.ended);
        }
        contacts.extend(detector.finish());
        assert_eq!(contacts.len(), found.contacts.len(), "{kind}");
        for (ours, theirs) in contacts.iter().zip(&found.contacts) {
            assert_eq!(
                (ours.onset, ours.detected, ours.end, ours.link),
                (theirs.onset, theirs.detected, theirs.end, theirs.link),
                "{kind}"
            );
            assert_eq!(&ours.peak[..2], &theirs.peak[..], "{kind}");
            assert_eq!(&ours.external[..2], &theirs.external[..], "{kind}");
        }
        // Every estimator of the external torque sees both pushes on the elbow, after its
        // start-up (the log starts in motion); PD estimates nothing.
        let pushes: Vec<_> = found.contacts.iter().filter(|c| c.onset > 0.1).collect();
        let expected = if kind == Kind::Pd { 0 } else { 2 };
        assert_eq!(pushes.len(), expected, "{kind}: {:?}", found.contacts);
        assert!(pushes.iter().all(|c| c.link == 1), "{kind}: {pushes:?}");
    }
}

/// The USDE's external torque `eps_hat + H_f` (eq. 4 with Lemma 2) recovers a constant external
/// torque as the GMO's and the MUDE's `d_hat` do, once the filter's transient has died out: an
/// `H` left unfiltered (0.4 N m off), of the wrong sign or without the known friction misses it
/// by far more, and `H` taken at the sample instead of over the interval (1e-3) fails too.
#[test]
fn the_usde_residual_recovers_a_constant_external_torque_like_the_gmo_and_the_mude() {
    let d = [1.5, -0.7];
    for (kind, r) in residuals_on_a_known_motion(d, usde_core::control_loop::Velocity::Measured) {
        let mut worst = 0.0_f64;
        for j in 0..2 {
            for x in &r[j][5000..] {
                let e = (x - d[j]).abs();
                assert!(e.is_finite(), "{kind:?}: a non-finite residual");
                worst = worst.max(e);
            }
        }
        // The GMO and MUDE take each interval's acceleration terms at a sample (1e-3 N m here);
        // the USDE's `H_f` averages `H` over the interval, as its `eps_hat` is exact (SPEC 7).
        let tolerance = if kind == usde_core::compose::Kind::Usde {
            1e-4
        } else {
            2e-3
        };
        assert!(worst < tolerance, "{kind:?}: off by {worst} N m");
    }
}

/// On a log without velocities every kind reads the velocity the loop differentiates (a 2 ms
/// filter here), as the same loop on a drive does (so a log's detection is the drive's, bit for
/// bit): the USDE's `H_f` takes `H` at that velocity, as the GMO's `d_hat` does. Measured: the two
/// agree to 2.9e-4 N m and the USDE misses `d` by 2.3e-3 N m (the same as at central differences
/// of the positions, which an earlier version used and no drive has).
#[test]
fn without_velocities_the_usde_residual_reads_the_loop_s_velocity_like_the_gmo() {
    use usde_core::compose::Kind;
    let d = [1.5, -0.7];
    let velocity = usde_core::control_loop::Velocity::FromPosition { filter: 0.002 };
    let r = residuals_on_a_known_motion(d, velocity);
    let of = |k: Kind| &r.iter().find(|(kind, _)| *kind == k).unwrap().1;
    let (usde, gmo) = (of(Kind::Usde), of(Kind::Gmo));
    let (mut apart, mut off) = (0.0_f64, 0.0_f64);
    for j in 0..2 {
        for (x, y) in usde[j][5000..].iter().zip(&gmo[j][5000..]) {
            assert!(x.is_finite() && y.is_finite());
            apart = apart.max((x - y).abs());
            off = off.max((x - d[j]).abs());
        }
    }
    assert!(apart < 1e-3, "the USDE and the GMO {apart} N m apart");
    assert!(off < 5e-3, "off by {off} N m");
}
