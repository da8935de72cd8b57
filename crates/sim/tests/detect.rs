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
