//! `usde rt-bench` end to end: a short run on the SCARA and the Panda-like arm writes its
//! report, counts every tick, finds no allocation in the step, and bad flags are named.

mod common;

use common::{repo, usde};

fn report(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("rt-bench.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn ordered(f: &serde_json::Value) -> bool {
    let keys = ["min", "p50", "p99", "p99_9", "p99_99", "max"];
    let v: Vec<u64> = keys.iter().map(|k| f[k].as_u64().unwrap()).collect();
    v.windows(2).all(|w| w[0] <= w[1])
}

#[test]
fn a_short_run_writes_the_report_with_every_tick_and_no_allocation() {
    let dir = tempfile::tempdir().unwrap();
    let panda = repo().join("models/panda-like.urdf");
    for (arm, estimator, joints) in [("scara", "usde", 2), (panda.to_str().unwrap(), "mude", 7)] {
        let out = dir.path().join(estimator);
        let o = usde(&[
            "rt-bench",
            "--arm",
            arm,
            "--estimator",
            estimator,
            "--ticks",
            "3000",
            "--warmup",
            "100",
            "--rate",
            "4000",
            "--no-rt",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r = report(&out);
        assert_eq!(r["ticks"], 3000);
        assert_eq!(r["estimator"], estimator);
        assert_eq!(r["joints"].as_array().unwrap().len(), joints);
        assert_eq!(r["period_ns"], 250_000);
        assert_eq!(r["budget_ns"], 250_000);
        assert_eq!(r["allocations"], 0);
        assert_eq!(r["rejected_ticks"], 0);
        assert_eq!(r["sched_fifo"]["asked"], false);
        for d in ["step_ns", "wake_latency_ns", "period_measured_ns"] {
            assert!(ordered(&r[d]), "{d}: {}", r[d]);
        }
        assert!(r["step_ns"]["min"].as_u64().unwrap() > 0);
        // The periods average the rate's: absolute deadlines, skipped ones counted as missed.
        let mean = r["period_measured_ns"]["mean"].as_f64().unwrap();
        let missed = r["missed_deadlines"].as_f64().unwrap();
        let per_deadline = mean * 3000.0 / (3000.0 + missed);
        assert!(
            (125_000.0..500_000.0).contains(&per_deadline),
            "{per_deadline}"
        );
        let md = std::fs::read_to_string(out.join("rt-bench.md")).unwrap();
        assert!(md.contains("| step (the controller's own cost) |"), "{md}");
        assert!(md.contains("SCHED_FIFO: not asked"), "{md}");
        for f in ["rt-bench.svg", "rt-bench.png"] {
            assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
        }
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.contains("wrote 4 files"), "{stdout}");
    }
}

#[test]
fn asking_for_real_time_says_what_was_granted() {
    let dir = tempfile::tempdir().unwrap();
    let o = usde(&[
        "rt-bench",
        "--arm",
        "scara",
        "--ticks",
        "200",
        "--rate",
        "5000",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = report(dir.path());
    for what in ["sched_fifo", "memory_locked"] {
        assert_eq!(r[what]["asked"], true);
        // Granted or not, the report says which and why.
        let granted = r[what]["granted"].as_bool().unwrap();
        let detail = r[what]["detail"].as_str().unwrap();
        assert!(granted || !detail.is_empty(), "{what}: {}", r[what]);
    }
    if r["sched_fifo"]["granted"] == true {
        assert_eq!(r["sched_fifo"]["detail"], "priority 80");
    }
    if r["memory_locked"]["granted"] == true {
        assert_eq!(r["memory_locked"]["detail"], "MCL_CURRENT | MCL_FUTURE");
    }
}

#[test]
fn bad_flags_are_named_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (flag, value, says) in [
        ("--rate", "0", "--rate"),
        ("--rate", "nan", "--rate"),
        ("--ticks", "0", "--ticks"),
        ("--budget", "-1", "--budget"),
        ("--priority", "120", "--priority"),
        ("--spin", "0.01", "--spin"),
        (
            "--estimator",
            "lqr",
            "[possible values: pd, ndo, usde, mude, gmo]",
        ),
        ("--arm", "no-such.urdf", "no-such.urdf"),
    ] {
        let mut args = vec!["rt-bench", flag, value, "--out", out.to_str().unwrap()];
        if flag != "--arm" {
            args.extend(["--arm", "scara"]);
        }
        if flag != "--ticks" {
            args.extend(["--ticks", "10"]);
        }
        let o = usde(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{flag} {value}");
        assert!(err.contains(says), "{flag} {value}: {err}");
        assert!(!out.exists(), "{flag} {value} left {}", out.display());
    }
}
