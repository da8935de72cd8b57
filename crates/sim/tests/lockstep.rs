//! Runs stepped in lockstep (`Scenario::lockstep`, `simulate::sampled_lanes`) give the traces
//! of the same runs one at a time, to the last bit of every column, whatever differs between
//! the lanes: gains, plant friction, disturbances (shared or not), torque limits, noise seeds,
//! an arm from a URDF, a lane that diverges or is rejected while the others run on.

use usde_sim::{Kind, RunResult, RunStatus, Scenario};

const EXP_SINE: &str = include_str!("../../../scenarios/paper-exp-sine.toml");
const NOISE: &str = include_str!("../../../scenarios/exp-sine-noise.toml");
const SATURATION: &str = include_str!("../../../scenarios/saturation-step.toml");
const GRAVITY_2R: &str = include_str!("../../../scenarios/gravity-2r.toml");

fn scenario(text: &str, edits: &[(&str, &str)]) -> Scenario {
    let mut text = text.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "edit target {from:?} missing");
        text = text.replacen(from, to, 1);
    }
    let dir = env!("CARGO_MANIFEST_DIR");
    Scenario::from_toml(&format!("{dir}/../../scenarios/test.toml"), &text).unwrap()
}

/// Every column of two runs' traces, bit for bit (NaN included, and up to where a run stopped),
/// and the same status.
fn assert_same(a: &RunResult, b: &RunResult, what: &str) {
    assert_eq!(a.status, b.status, "{what}");
    let (ca, cb) = (a.trace.columns(), b.trace.columns());
    assert_eq!(ca.len(), cb.len(), "{what}");
    for ((name, x), (_, y)) in ca.iter().zip(&cb) {
        assert_eq!(x.len(), y.len(), "{what}: {name}");
        for (i, (x, y)) in x.iter().zip(y.iter()).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "{what}: {name}[{i}] {x} vs {y}");
        }
    }
}

/// `lockstep` of `scenarios` for every controller is the runs one at a time.
fn lockstep_is_one_at_a_time(scenarios: &[Scenario]) -> Vec<Vec<RunResult>> {
    let refs: Vec<&Scenario> = scenarios.iter().collect();
    let mut all = Vec::new();
    for kind in Kind::ALL {
        let together = Scenario::lockstep(&refs, kind, &|_| {})
            .unwrap_or_else(|| panic!("{kind:?}: these runs can be stepped together"));
        assert_eq!(together.len(), scenarios.len());
        for (k, (s, t)) in scenarios.iter().zip(&together).enumerate() {
            assert_same(
                t,
                &s.run_kept(kind, &|_| {}),
                &format!("{kind:?}, lane {k}"),
            );
        }
        all.push(together);
    }
    all
}

const SHORT: (&str, &str) = ("duration = 10.0", "duration = 1.5");

#[test]
fn four_grid_points_of_paper_exp_sine_are_their_runs_to_the_last_bit() {
    let lanes: Vec<Scenario> = ["\nk = 0.3", "\nk = 0.005", "\nk = 0.05", "\nk = 0.5"]
        .iter()
        .map(|k| scenario(EXP_SINE, &[SHORT, ("\nk = 0.3", k)]))
        .collect();
    let runs = lockstep_is_one_at_a_time(&lanes);
    // The lanes did differ (else the test could not see one lane's numbers in another's).
    let rmse = |lane: usize| runs[2][lane].metrics.as_ref().unwrap().rmse_e[0];
    assert!(rmse(0) != rmse(1) && rmse(1) != rmse(2));
}

#[test]
fn lanes_with_different_plants_disturbances_limits_and_noise_are_their_runs() {
    let lanes = [
        // Its own disturbance frequency: the additive torques are not shared.
        scenario(EXP_SINE, &[SHORT, ("frequency = 3.33", "frequency = 2.0")]),
        // No friction in the plant, torque limits on the drive.
        scenario(
            EXP_SINE,
            &[
                SHORT,
                ("[plant.friction]\nell = 0.1\nzeta = [0.541, 0.876]\npsi = [0.0676, 0.088]\nsign = \"paper\"\n", ""),
                ("substeps = 10", "substeps = 10\ntorque_limits = [1.0, 1.0]"),
            ],
        ),
        // Physical friction, a second disturbance.
        scenario(
            EXP_SINE,
            &[
                SHORT,
                ("sign = \"paper\"", "sign = \"physical\""),
                (
                    "[reference]",
                    "[[plant.disturbance]]\nkind = \"constant\"\nvalue = [0.2, -0.1]\n\n[reference]",
                ),
            ],
        ),
        scenario(EXP_SINE, &[SHORT]),
    ];
    lockstep_is_one_at_a_time(&lanes);
}

#[test]
fn noise_seeds_and_a_saturating_drive_run_in_lockstep_as_alone() {
    let seeds: Vec<Scenario> = ["seed = 1", "seed = 2", "seed = 3"]
        .iter()
        .map(|s| {
            scenario(
                NOISE,
                &[("duration = 10.0", "duration = 1.5"), ("seed = 1", s)],
            )
        })
        .collect();
    lockstep_is_one_at_a_time(&seeds);
    let sat: Vec<Scenario> = ["torque_limits = [2.0, 2.0]", "torque_limits = [1.0, 3.0]"]
        .iter()
        .map(|l| scenario(SATURATION, &[("torque_limits = [2.0, 2.0]", l)]))
        .collect();
    lockstep_is_one_at_a_time(&sat);
}

#[test]
fn loops_in_f32_run_in_lockstep_as_alone() {
    let lanes: Vec<Scenario> = ["\nk = 0.3", "\nk = 0.05"]
        .iter()
        .map(|k| {
            let f32 = ("substeps = 10", "substeps = 10\nscalar = \"f32\"");
            scenario(EXP_SINE, &[SHORT, ("\nk = 0.3", k), f32])
        })
        .collect();
    assert_eq!(lanes[0].parameters().scalar, "f32");
    lockstep_is_one_at_a_time(&lanes);
}

#[test]
fn an_arm_from_a_urdf_runs_in_lockstep_as_alone() {
    let lanes: Vec<Scenario> = ["\nk = 0.02", "\nk = 0.01"]
        .iter()
        .map(|k| {
            scenario(
                GRAVITY_2R,
                &[("duration = 10.0", "duration = 2.0"), ("\nk = 0.02", k)],
            )
        })
        .collect();
    lockstep_is_one_at_a_time(&lanes);
}

#[test]
fn a_lane_that_diverges_stops_and_the_others_run_on() {
    let lanes = [
        scenario(EXP_SINE, &[SHORT]),
        scenario(EXP_SINE, &[SHORT, ("K = [5.0, 5.0]", "K = [5e5, 5e5]")]),
        scenario(EXP_SINE, &[SHORT, ("\nk = 0.3", "\nk = 0.05")]),
    ];
    let runs = lockstep_is_one_at_a_time(&lanes);
    let diverged = |r: &RunResult| matches!(r.status, RunStatus::Diverged(_));
    let failed = runs.iter().filter(|r| diverged(&r[1])).count();
    assert!(
        failed >= 4,
        "the stiff lane fails for most controllers ({failed} of 5)"
    );
    assert!(runs
        .iter()
        .all(|r| r[0].status.is_ok() && r[2].status.is_ok()));
    // A stopped lane keeps what it recorded, with no metrics.
    for r in runs.iter().filter(|r| diverged(&r[1])) {
        assert!(r[1].metrics.is_none() && !r[1].trace.t.is_empty());
        assert!(r[1].trace.t.len() < r[0].trace.t.len());
    }
}

#[test]
fn runs_that_cannot_share_ticks_are_not_stepped_together() {
    let a = scenario(EXP_SINE, &[SHORT]);
    let b = scenario(EXP_SINE, &[SHORT, ("period = 1.25e-3", "period = 1e-3")]);
    let c = scenario(EXP_SINE, &[SHORT, ("substeps = 10", "substeps = 5")]);
    let d = scenario(GRAVITY_2R, &[("duration = 10.0", "duration = 1.5")]);
    for pair in [[&a, &b], [&a, &c], [&a, &d]] {
        assert!(Scenario::lockstep(&pair, Kind::Usde, &|_| {}).is_none());
    }
    assert!(Scenario::lockstep(&[&a], Kind::Usde, &|_| {}).is_none());
    assert!(Scenario::lockstep(&[&a, &a, &a, &a, &a], Kind::Usde, &|_| {}).is_none());
    // run_together falls back to one at a time, in order.
    let runs = Scenario::run_together(&[&a, &b, &d, &c, &a], Kind::Usde, &|_| {});
    for (s, r) in [&a, &b, &d, &c, &a].iter().zip(&runs) {
        assert_same(r, &s.run_kept(Kind::Usde, &|_| {}), s.name());
    }
}

#[test]
fn lockstep_reports_the_progress_of_the_runs_alone() {
    use std::sync::atomic::{AtomicU64, Ordering};
    let lanes: Vec<Scenario> = ["\nk = 0.3", "\nk = 0.05", "\nk = 0.5"]
        .iter()
        .map(|k| scenario(EXP_SINE, &[SHORT, ("\nk = 0.3", k)]))
        .collect();
    let refs: Vec<&Scenario> = lanes.iter().collect();
    let (together, alone) = (AtomicU64::new(0), AtomicU64::new(0));
    Scenario::lockstep(&refs, Kind::Usde, &|n| {
        together.fetch_add(n, Ordering::SeqCst);
    })
    .unwrap();
    for s in &lanes {
        s.run(Kind::Usde, &|n| {
            alone.fetch_add(n, Ordering::SeqCst);
        })
        .unwrap();
    }
    let expected: u64 = lanes.iter().map(|s| s.output_samples()).sum();
    assert_eq!(together.into_inner(), expected);
    assert_eq!(alone.into_inner(), expected);
}

#[test]
fn a_sweeps_rows_are_the_metrics_of_its_runs_one_at_a_time() {
    use usde_sim::sweep;
    // Seven points: groups of four and three on one core, fewer on more.
    let text = EXP_SINE.replacen(SHORT.0, SHORT.1, 1);
    let axes = [sweep::parse_axis("gains.k=log:0.005:0.5:7").unwrap()];
    let dir = env!("CARGO_MANIFEST_DIR");
    let source = format!("{dir}/../../scenarios/test.toml");
    let read = usde_sim::files_beside(&source);
    let budget = usde_sim::Budget::default();
    let points = sweep::prepare(&source, &text, &read, &axes, None, &budget).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (rows, finished) = sweep::run_points(&points, &stop, &|_| {}).unwrap();
    assert_eq!(finished, 7);
    assert_eq!(rows.len(), 7 * 5 * 2);
    for row in &rows {
        let (_, s) = &points[row.point];
        let alone = s.run(row.controller, &|_| {}).unwrap().metrics.unwrap();
        let j = row.joint - 1;
        assert_eq!(row.rmse_e.to_bits(), alone.rmse_e[j].to_bits(), "{row:?}");
        assert_eq!(
            row.max_abs_e_late.to_bits(),
            alone.max_abs_e_late[j].to_bits()
        );
        let est = alone.rms_est_err.as_ref().map_or(f64::NAN, |v| v[j]);
        assert_eq!(row.rms_est_err.to_bits(), est.to_bits(), "{row:?}");
    }
}
