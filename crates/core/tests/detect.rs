//! The collision detector: onset, confirmation after the minimum duration, hysteresis,
//! isolation, a band scheduled on the motion, NaN, and its parameters refused by name.

use usde_core::detect::{Band, Detection, Detector, Event};
use usde_core::Vector;

const TS: f64 = 1e-3;

/// Runs `detector` over `n` samples of `r(t)` at 1 kHz (velocity `qd(t)`, torque 0) and
/// returns the events, the log's last one closed by `finish`.
fn events<const N: usize>(
    detector: &Detector<N>,
    n: usize,
    r: impl Fn(f64) -> Vector<N>,
    qd: impl Fn(f64) -> Vector<N>,
) -> (Vec<Event<N>>, Vec<Detection<N>>) {
    let mut state = detector.init_state();
    let (mut out, mut trace) = (Vec::new(), Vec::new());
    for i in 0..n {
        let t = i as f64 * TS;
        let d = detector.step(&mut state, t, &r(t), &qd(t), &Vector::zeros());
        out.extend(d.ended);
        trace.push(d);
    }
    out.extend(detector.finish(&mut state));
    (out, trace)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

fn pulse(t: f64, from: f64, to: f64) -> f64 {
    if (from - 1e-9..to - 1e-9).contains(&t) {
        1.0
    } else {
        0.0
    }
}

#[test]
fn a_contact_is_confirmed_after_the_minimum_duration_and_isolated_to_its_last_joint() {
    let detector = Detector::new(Band::fixed(Vector::<3>::new(2.0, 2.2, 1.0)), 5e-3, 0.5).unwrap();
    // 5 N m on joint 2 and 1.5 N m on joint 3 from 1.0 to 1.2 s (joint 1's 1.5 N m stays below
    // its 2 N m), the estimate rising over 10 ms.
    let r = |t: f64| {
        let rise = ((t - 1.0) / 0.01).clamp(0.0, 1.0) * pulse(t, 1.0, 1.2);
        Vector::<3>::new(1.5 * rise, 5.0 * rise, 1.5 * rise)
    };
    let (ev, trace) = events(&detector, 2000, r, |_| Vector::zeros());
    assert_eq!(ev.len(), 1, "{ev:?}");
    let e = ev[0];
    // Joint 2 passes 2.2 N m at 1.005 s (2.5 N m), confirmed 5 ms later.
    assert!(close(e.onset, 1.005) && close(e.detected, 1.010), "{e:?}");
    assert!(close(e.end, 1.2), "{e:?}");
    assert_eq!(e.joints, [false, true, true]);
    assert_eq!(e.link, 2);
    assert!(close(e.peak[1], 5.0) && close(e.peak[0], 1.5));
    // The external torque at the largest excess: the plateau.
    assert!(close(e.external[1], 5.0) && close(e.external[2], 1.5));
    // In contact from the confirmation to the end of the quiet spell's minimum duration.
    let on: Vec<usize> = (0..trace.len()).filter(|&i| trace[i].in_contact).collect();
    assert_eq!((on[0], *on.last().unwrap()), (1010, 1204));
    assert_eq!(trace.iter().filter(|d| d.started).count(), 1);
}

#[test]
fn a_spike_shorter_than_the_minimum_duration_is_no_contact() {
    let detector = Detector::new(Band::fixed(Vector::<2>::repeat(1.0)), 5e-3, 0.8).unwrap();
    // Above for 4 samples: 3 ms from the first to the last, short of 5 ms.
    let r = |t: f64| Vector::<2>::new(0.0, 3.0 * pulse(t, 0.5, 0.504));
    assert!(events(&detector, 1000, r, |_| Vector::zeros()).0.is_empty());
    // 6 samples (5 ms) are a contact.
    let r = |t: f64| Vector::<2>::new(0.0, 3.0 * pulse(t, 0.5, 0.506));
    assert_eq!(events(&detector, 1000, r, |_| Vector::zeros()).0.len(), 1);
    // With no minimum duration, the first sample above is a contact.
    let detector = Detector::new(Band::fixed(Vector::<2>::repeat(1.0)), 0.0, 0.8).unwrap();
    let r = |t: f64| Vector::<2>::new(3.0 * pulse(t, 0.5, 0.501), 0.0);
    let (ev, _) = events(&detector, 1000, r, |_| Vector::zeros());
    assert!(ev.len() == 1 && close(ev[0].onset, 0.5) && close(ev[0].detected, 0.5));
}

#[test]
fn hysteresis_keeps_a_contact_that_dips_below_the_band_but_not_the_release_level() {
    let band = Band::fixed(Vector::<1>::new(2.0));
    // 3 N m, then 1.5 N m (below 2, above 0.5 x 2) for 100 ms, then 3 again, then 0.
    let r = |t: f64| {
        Vector::<1>::new(
            3.0 * pulse(t, 0.1, 0.2) + 1.5 * pulse(t, 0.2, 0.3) + 3.0 * pulse(t, 0.3, 0.4),
        )
    };
    let one = Detector::new(band, 2e-3, 0.5).unwrap();
    let (ev, _) = events(&one, 600, r, |_| Vector::zeros());
    assert!(ev.len() == 1 && close(ev[0].end, 0.4), "{ev:?}");
    // Released at the band itself (release = 1), the dip ends it: two contacts.
    let two = Detector::new(band, 2e-3, 1.0).unwrap();
    let (ev, _) = events(&two, 600, r, |_| Vector::zeros());
    assert!(
        ev.len() == 2 && close(ev[0].end, 0.2) && close(ev[1].onset, 0.3),
        "{ev:?}"
    );
}

#[test]
fn a_band_scheduled_on_the_velocity_ignores_model_error_in_fast_motion() {
    // Model error 1.5 |q'| N m; a contact of 3 N m at 0.6 s, while q' = 2 rad/s.
    let r = |t: f64| Vector::<1>::new(1.5 * 2.0 + 3.0 * pulse(t, 0.6, 0.7));
    let qd = |_: f64| Vector::<1>::new(2.0);
    let fixed = Detector::new(Band::fixed(Vector::<1>::new(2.0)), 2e-3, 0.8).unwrap();
    let (ev, _) = events(&fixed, 1000, r, qd);
    // The fixed band sees motion as one long contact.
    assert!(
        ev.len() == 1 && close(ev[0].onset, 0.0) && close(ev[0].end, 0.999),
        "{ev:?}"
    );
    let scheduled = Band {
        base: Vector::<1>::new(1.0),
        velocity: Vector::<1>::new(2.0),
        torque: Vector::<1>::zeros(),
    };
    assert_eq!(
        scheduled.at(&Vector::<1>::new(-2.0), &Vector::zeros())[0],
        5.0
    );
    let detector = Detector::new(scheduled, 2e-3, 0.8).unwrap();
    let (ev, _) = events(&detector, 1000, r, qd);
    assert!(
        ev.len() == 1 && close(ev[0].onset, 0.6) && close(ev[0].end, 0.7),
        "{ev:?}"
    );
    // ... and on the torque alike.
    let on_torque = Band {
        base: Vector::<1>::new(1.0),
        velocity: Vector::<1>::zeros(),
        torque: Vector::<1>::new(0.1),
    };
    assert_eq!(
        on_torque.at(&Vector::zeros(), &Vector::<1>::new(-30.0))[0],
        4.0
    );
}

#[test]
fn a_nan_residual_is_no_evidence_of_free_motion() {
    let detector = Detector::new(Band::fixed(Vector::<2>::repeat(1.0)), 2e-3, 0.8).unwrap();
    let r = |t: f64| {
        Vector::<2>::new(
            0.0,
            if (0.2..0.3).contains(&t) {
                f64::NAN
            } else {
                0.0
            },
        )
    };
    let (ev, _) = events(&detector, 500, r, |_| Vector::zeros());
    assert_eq!(ev.len(), 1);
    assert!(ev[0].peak[1].is_nan() && ev[0].link == 1);
}

#[test]
fn a_contact_open_at_the_end_of_the_log_ends_at_its_last_sample() {
    let detector = Detector::new(Band::fixed(Vector::<1>::new(1.0)), 0.0, 0.8).unwrap();
    let (ev, _) = events(
        &detector,
        100,
        |t| Vector::<1>::new(if t > 0.05 { 2.0 } else { 0.0 }),
        |_| Vector::zeros(),
    );
    assert!(ev.len() == 1 && close(ev[0].end, 0.099), "{ev:?}");
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let good = Band::fixed(Vector::<2>::repeat(1.0));
    let cases: [(Band<2>, f64, f64, &str); 7] = [
        (
            Band::fixed(Vector::<2>::new(1.0, 0.0)),
            0.0,
            0.5,
            "`band.base` must be finite and positive",
        ),
        (
            Band::fixed(Vector::<2>::new(f64::NAN, 1.0)),
            0.0,
            0.5,
            "`band.base`",
        ),
        (
            Band {
                velocity: Vector::<2>::new(0.0, -1.0),
                ..good
            },
            0.0,
            0.5,
            "`band.velocity` must be finite and not negative",
        ),
        (
            Band {
                torque: Vector::<2>::new(f64::INFINITY, 0.0),
                ..good
            },
            0.0,
            0.5,
            "`band.torque`",
        ),
        (
            good,
            -1e-3,
            0.5,
            "`min_duration` must be finite and not negative",
        ),
        (good, 0.0, 0.0, "`release` must be in (0, 1]"),
        (good, 0.0, 1.5, "`release` must be in (0, 1]"),
    ];
    for (band, min_duration, release, message) in cases {
        let e = Detector::new(band, min_duration, release).unwrap_err();
        assert!(
            e.to_string().contains(message),
            "{e} does not say {message:?}"
        );
    }
}
