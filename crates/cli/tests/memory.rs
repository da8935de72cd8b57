//! A long log costs at most three times its file's size (issue 33: `usde detect` peaked at 13
//! times): the file's bytes are let go once parsed, the columns are sized once, the residual
//! takes the log's own columns, and a figure's series are decimated as they are made. Alone in
//! its test binary, so that the children's peak is this command's.

mod common;

use common::{repo, usde};

/// The largest resident set of any child process waited for so far \[bytes\].
fn children_peak() -> u64 {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage writes a rusage into the pointer it is given.
    let usage = unsafe {
        assert_eq!(
            libc::getrusage(libc::RUSAGE_CHILDREN, usage.as_mut_ptr()),
            0
        );
        usage.assume_init()
    };
    usage.ru_maxrss as u64 * 1024
}

#[test]
fn a_long_log_is_detected_in_at_most_three_times_its_size() {
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("long.csv");
    let mut text = String::with_capacity(40 << 20);
    text.push_str("t,q1,q2,dq1,dq2,tau1,tau2\n");
    for i in 0..1_000_000 {
        let t = i as f64 * 1e-3;
        let push = if i % 100_000 > 99_000 { 20.0 } else { 0.0 };
        text.push_str(&format!("{t:.3},{t:.3},0.1,1,0,{},0.2\n", 1.3 + push));
    }
    std::fs::write(&log, &text).unwrap();
    let size = text.len() as u64;
    drop(text);
    // What the binary itself takes, on a small log.
    let small = tmp.path().join("small.csv");
    let head: String = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .take(5000)
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&small, head).unwrap();
    let urdf = repo().join("models/vertical-2r.urdf");
    let detect = |log: &std::path::Path, out: &str| {
        let out = tmp.path().join(out);
        let o = usde(&[
            "detect",
            "--arm",
            urdf.to_str().unwrap(),
            "--log",
            log.to_str().unwrap(),
            "--gravity",
            "0,0,0",
            "--threshold",
            "5",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        children_peak()
    };
    let base = detect(&small, "small");
    let peak = detect(&log, "long");
    assert!(peak > base, "{peak} {base}");
    let ratio = (peak - base) as f64 / size as f64;
    eprintln!("{size} bytes: peak {peak} bytes, {base} for a small log; {ratio:.2} times the file");
    assert!(ratio <= 3.0, "{ratio:.2} times the file's {size} bytes");
    // And the answer is the right one: a contact in each of the ten pushes, none elsewhere.
    let events = std::fs::read_to_string(tmp.path().join("long/events.csv")).unwrap();
    let onsets: Vec<f64> = events
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(onsets.len(), 10, "{events}");
    for (k, onset) in onsets.iter().enumerate() {
        let push = k as f64 * 100.0 + 99.0;
        assert!((push..push + 0.01).contains(onset), "{events}");
    }
}
