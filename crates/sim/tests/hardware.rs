//! The hardware step in closed loop: a saturating drive (the estimator fed the applied torque,
//! not the command, does not wind up) and an `f32` loop against the `f64` one.

use usde_sim::{Kind, Scenario};

const SATURATION: &str = include_str!("../../../scenarios/saturation-step.toml");
const EXP_SINE: &str = include_str!("../../../scenarios/paper-exp-sine.toml");

fn edited(text: &str, edits: &[(&str, &str)]) -> Scenario {
    let mut text = text.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "edit target {from:?} missing");
        text = text.replacen(from, to, 1);
    }
    Scenario::from_toml("test", &text).unwrap()
}

/// (overshoot past the 1.5 rad target, largest |command|, final error) over both joints.
fn step_response(s: &Scenario, kind: Kind) -> (f64, f64, f64) {
    let tr = s.run(kind, &|_| {}).unwrap().trace;
    let mut overshoot = f64::NEG_INFINITY;
    let mut peak = 0.0_f64;
    for j in 0..2 {
        for i in 0..tr.len() {
            assert!(tr.q[j][i].is_finite() && tr.tau[j][i].is_finite());
            overshoot = overshoot.max(tr.q[j][i] - 1.5);
            peak = peak.max(tr.tau[j][i].abs());
        }
    }
    let last = tr.len() - 1;
    let final_error = (0..2)
        .map(|j| (tr.q[j][last] - 1.5).abs())
        .fold(0.0, f64::max);
    (overshoot, peak, final_error)
}

#[test]
fn a_saturating_drive_does_not_wind_up_the_estimators_fed_the_applied_torque() {
    // SCARA, drive clipped at 2 N m, 1.5 rad step, k = 0.01.
    let applied = edited(SATURATION, &[]);
    let naive = edited(
        SATURATION,
        &[(
            "torque_feedback = \"applied\"",
            "torque_feedback = \"commanded\"",
        )],
    );
    for kind in [Kind::Usde, Kind::Mude, Kind::Gmo, Kind::Ndo] {
        let (overshoot, peak, final_error) = step_response(&applied, kind);
        println!(
            "{}: applied torque fed back: overshoot {overshoot:.4} rad, peak command {peak:.2} N m, final error {final_error:.4} rad",
            kind.name()
        );
        assert!(overshoot <= 0.01, "{}: overshoot {overshoot}", kind.name());
        assert!(peak <= 10.0 * 2.0, "{}: command {peak} N m", kind.name());
        assert!(
            final_error < 0.05,
            "{}: final error {final_error}",
            kind.name()
        );
        // The same loop fed its unclamped command winds up: the check above can fail.
        let (overshoot, peak, _) = step_response(&naive, kind);
        println!(
            "{}: command fed back: overshoot {overshoot:.4} rad, peak command {peak:.1} N m",
            kind.name()
        );
        assert!(
            overshoot > 0.05 && peak > 10.0 * 2.0,
            "{}: no windup",
            kind.name()
        );
    }
}

#[test]
fn an_f32_loop_tracks_within_one_percent_of_the_f64_loop() {
    let f64_run = edited(EXP_SINE, &[]);
    let f32_run = edited(
        EXP_SINE,
        &[("substeps = 10", "substeps = 10\nscalar = \"f32\"")],
    );
    for kind in Kind::ALL {
        let a = f64_run.run(kind, &|_| {}).unwrap();
        let b = f32_run.run(kind, &|_| {}).unwrap();
        for j in 0..2 {
            let (x, y) = (
                a.metrics.as_ref().unwrap().rmse_e[j],
                b.metrics.as_ref().unwrap().rmse_e[j],
            );
            let rel = (y - x).abs() / x;
            println!(
                "{} joint {j}: rmse_e f64 {x:.6e}, f32 {y:.6e} ({:.3} %)",
                kind.name(),
                100.0 * rel
            );
            assert!(rel < 0.01, "{} joint {j}: f32 {y} vs f64 {x}", kind.name());
        }
        // Not the same computation: f32 rounding shows in the trace.
        assert_ne!(
            a.trace.tau,
            b.trace.tau,
            "{}: the f32 run is the f64 run",
            kind.name()
        );
    }
}

#[test]
fn urdf_effort_limits_feed_the_drive() {
    // The vertical 2R with its URDF's effort limits lowered to 8 and 1.5 N m (the shipped 50 and
    // 30 never bind on gravity-2r, whose torques peak near 12.6 and 2.0 N m).
    let dir = std::env::temp_dir().join(format!("usde-effort-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = include_str!("../../../models/vertical-2r.urdf")
        .replacen("effort=\"50\"", "effort=\"8\"", 1)
        .replacen("effort=\"30\"", "effort=\"1.5\"", 1);
    std::fs::write(dir.join("arm.urdf"), urdf).unwrap();
    let text = include_str!("../../../scenarios/gravity-2r.toml")
        .replace("../models/vertical-2r.urdf", "arm.urdf");
    let limited = text.replace("substeps = 10", "substeps = 10\ntorque_limits = \"urdf\"");
    let path = dir.join("s.toml").display().to_string();
    let free = Scenario::from_toml(&path, &text).unwrap();
    let limited = Scenario::from_toml(&path, &limited).unwrap();
    let peak = |s: &Scenario, j: usize| {
        let tr = s.run(Kind::Usde, &|_| {}).unwrap().trace;
        tr.tau[j].iter().fold(0.0_f64, |m, t| m.max(t.abs()))
    };
    for (j, limit) in [(0, 8.0), (1, 1.5)] {
        assert!(
            peak(&free, j) > limit,
            "joint {j}: the limit would not bind"
        );
        assert!(
            peak(&limited, j) <= limit,
            "joint {j}: {} > {limit}",
            peak(&limited, j)
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
    // "urdf" on the SCARA, and a wrong count, are one-line errors naming the field.
    let scara = SATURATION.replace("torque_limits = [2.0, 2.0]", "torque_limits = \"urdf\"");
    let e = Scenario::from_toml("s.toml", &scara)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("execution.torque_limits") && e.contains("URDF"),
        "{e}"
    );
    let short = SATURATION.replace("torque_limits = [2.0, 2.0]", "torque_limits = [2.0]");
    let e = Scenario::from_toml("s.toml", &short)
        .unwrap_err()
        .to_string();
    assert!(e.contains("execution.torque_limits"), "{e}");
}
