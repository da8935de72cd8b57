//! Hostile logs (issue 33): a number from the input is bounded before it sizes anything, a log
//! no row of which can be used is an error (not an empty answer), a column holds one signal, a
//! log of more joints than the arm's is refused, and a NaN time is a skipped row, not a clock.

use usde_core::compose::Kind;
use usde_core::dynamic::{Config, DynArm};
use usde_sim::log::{Layout, Log, MAX_COLUMNS};
use usde_sim::offline;

fn joints(n: usize) -> Vec<String> {
    (1..=n).map(|j| format!("joint_{j}")).collect()
}

/// A 2-joint log of `rows` rows at 1 kHz, `edit(i, t)` giving each row's text after `t`.
fn log_text(header: &str, rows: usize, edit: impl Fn(usize, f64) -> String) -> String {
    let mut text = format!("{header}\n");
    for i in 0..rows {
        let t = i as f64 * 1e-3;
        text += &edit(i, t);
        text.push('\n');
    }
    text
}

fn plain(rows: usize) -> String {
    log_text("t,q1,q2,dq1,dq2,tau1,tau2", rows, |_, t| {
        format!("{t},{},{},0.1,0.2,1.0,0.5", 0.1 * t, 0.2 * t)
    })
}

fn read(text: &str, layout: &Layout) -> Result<Log, String> {
    Log::read("log.csv", text, &joints(2), layout).map_err(|e| e.to_string())
}

#[test]
fn a_column_number_beyond_the_limit_is_refused_before_it_sizes_anything() {
    let limit = MAX_COLUMNS;
    for spec in [
        "q=1..4000000000".to_string(),
        format!("q=2..3, tau=4..{}", limit + 1),
        format!("t={}", 1_u64 << 40),
        "tau=1..9223372036854775807".to_string(),
    ] {
        let e = Layout::from_spec(&spec).unwrap_err();
        assert!(
            e.contains(&format!("at most {limit} columns")),
            "{spec}: {e}"
        );
    }
    let e = Layout::from_toml(&format!("q = [2, {}]\ntau = [4, 5]\n", limit + 7)).unwrap_err();
    assert!(e.contains(&format!("at most {limit} columns")), "{e}");
    // At the limit, a layout is taken (the file then says whether it has those columns).
    assert!(Layout::from_spec(&format!("q={}..{}", limit - 1, limit)).is_ok());
}

#[test]
fn a_log_no_row_of_which_can_be_used_is_an_error() {
    let nan_tau = log_text("t,q1,q2,dq1,dq2,tau1,tau2", 50, |_, t| {
        format!("{t},0,0,0,0,nan,1")
    });
    let nan_q = log_text("t,q1,q2,dq1,dq2,tau1,tau2", 50, |_, t| {
        format!("{t},0,inf,0,0,1,1")
    });
    let nan_qd = log_text("t,q1,q2,dq1,dq2,tau1,tau2", 50, |_, t| {
        format!("{t},0,0,nan,0,1,1")
    });
    // One good row is not two.
    let one_good = log_text("t,q1,q2,dq1,dq2,tau1,tau2", 50, |i, t| {
        let tau = if i == 10 { "1" } else { "nan" };
        format!("{t},0,0,0,0,{tau},1")
    });
    for (what, text) in [
        ("tau", nan_tau),
        ("q", nan_q),
        ("qd", nan_qd),
        ("one good row", one_good),
    ] {
        let e = read(&text, &Layout::default()).unwrap_err();
        assert!(
            e.contains("fewer than two rows with every value finite") && e.contains("line 2"),
            "{what}: {e}"
        );
    }
    // Values the estimator cannot use (its output is not finite) on every row: an error too.
    let huge = log_text("t,q1,q2,dq1,dq2,tau1,tau2", 50, |_, t| {
        format!("{t},0.5,0.5,1e200,1e200,1,1")
    });
    let log = read(&huge, &Layout::default()).unwrap();
    let config = Config::new(Kind::Mude, 2, 1e-3);
    let e = offline::estimate(&DynArm::scara(), &config, &log)
        .unwrap_err()
        .to_string();
    assert!(e.contains("skipped every row"), "{e}");
    // A good log still reads and estimates.
    let log = read(&plain(50), &Layout::default()).unwrap();
    assert!(offline::estimate(&DynArm::scara(), &config, &log).is_ok());
}

#[test]
fn a_column_holds_one_signal() {
    let text = plain(20);
    for (layout, words) in [
        // The time column taken as q1, by name and by number.
        (
            "t = \"t\"\nq = [\"t\", \"q2\"]\ntau = [\"tau1\", \"tau2\"]\n",
            "column `t` is both t and q of joint `joint_1`",
        ),
        (
            "q = [1, 3]\ntau = [6, 7]\n",
            "column `t` is both t and q of joint `joint_1`",
        ),
        // A torque column that is also a velocity.
        (
            "q = [2, 3]\ndq = [4, 5]\ntau = [5, 7]\n",
            "column `dq2` is both tau of joint `joint_1` and dq of joint `joint_2`",
        ),
        // One column for two joints.
        (
            "q = [2, 2]\ntau = [6, 7]\n",
            "column `q1` is both q of joint `joint_1` and q of joint `joint_2`",
        ),
    ] {
        let e = read(&text, &Layout::from_toml(layout).unwrap()).unwrap_err();
        assert!(e.contains(words), "{layout}: {e}");
    }
}

#[test]
fn a_log_of_more_joints_than_the_arm_is_refused_unless_a_layout_picks_the_columns() {
    let six = log_text(
        "t,q1,q2,q3,q4,q5,q6,tau1,tau2,tau3,tau4,tau5,tau6",
        20,
        |_, t| format!("{t},0,0,0,0,0,0,1,1,1,1,1,1"),
    );
    let e = read(&six, &Layout::default()).unwrap_err();
    assert!(
        e.contains("a column `q3`") && e.contains("more joints than the arm's 2"),
        "{e}"
    );
    // The loop's own names (q_meas, tau_applied) too.
    let loop_log = log_text(
        "t,q_meas1,q_meas2,q_meas3,tau_applied1,tau_applied2,tau_applied3",
        20,
        |_, t| format!("{t},0,0,0,1,1,1"),
    );
    let e = read(&loop_log, &Layout::default()).unwrap_err();
    assert!(e.contains("a column `q_meas3`"), "{e}");
    // Naming the columns to use is an answer.
    let picked = Layout::from_toml("q = [\"q1\", \"q2\"]\ntau = [\"tau1\", \"tau2\"]\n");
    assert_eq!(read(&six, &picked.unwrap()).unwrap().len(), 20);
}

#[test]
fn a_nan_time_is_a_skipped_row_and_the_next_row_is_used() {
    let text = log_text("t,q1,q2,dq1,dq2,tau1,tau2", 100, |i, t| {
        let t = match i {
            40 => "nan".to_string(),
            60 => "inf".to_string(),
            _ => format!("{t}"),
        };
        format!("{t},0.01,0.02,0.1,0.2,1.0,0.5")
    });
    let log = read(&text, &Layout::default()).unwrap();
    let warned = log.timing(10);
    assert!(
        warned
            .iter()
            .any(|w| w.contains("line 42: t = NaN is not a time")),
        "{warned:?}"
    );
    assert!(
        !warned
            .iter()
            .any(|w| w.contains("goes back from the previous row's NaN") || w.contains("line 43")),
        "the row after a NaN time is not blamed: {warned:?}"
    );
    let est = offline::estimate(&DynArm::scara(), &Config::new(Kind::Mude, 2, 1e-3), &log).unwrap();
    for (i, s) in est.status.iter().enumerate() {
        assert_eq!(s.is_ok(), i != 40 && i != 60, "row {i}: {s}");
    }
}
