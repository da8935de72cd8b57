//! Reading a robot's log: delimited text as robots write it, into time, positions, velocities
//! and torques per joint.
//!
//! **Default layout** (what `usde run` writes): a header with `t` \[s\], `q1..qn`, `tau1..taun`
//! and optionally `dq1..dqn` or `qd1..qdn`; where the log holds `q_meas1..`, `qd_meas1..` and
//! `tau_applied1..` (what the loop measured, the velocity it used, the torque the drive applied)
//! those are read instead. Other columns are ignored.
//!
//! **A robot's own layout** ([`Layout`]): each signal's columns by name, by a pattern (`pos_*`,
//! where `*` stands for a joint's number or its name in the arm), or by column number (1 is the
//! first; `2..7` a range); a scale and offset per signal or per joint (a motor current times the
//! drive's torque constant is a torque); time in s, ms, us or ns, or no time column and a rate;
//! a header or none (a first line of numbers is data). As a one-line spec,
//! `t=time, t_unit=ms, q=pos_*, dq=vel_*, tau=cur_*, tau_scale=0.12`, or as a TOML file with the
//! same keys ([`Layout::from_toml`]).
//!
//! The delimiter is the header's: a comma, semicolon, tab or `|`, whichever the first line holds
//! most of, or runs of spaces where it holds none of them ([`Delimiter::sniff`]), unless the
//! layout names one.
//!
//! **ROS 2 bags**: `sensor_msgs/msg/JointState` from an MCAP file, joints matched by name
//! ([`bag`]); [`Log::open`] tells a bag from text by its first bytes.
//!
//! Time is kept as it is: jitter and gaps stay in the log (the estimator steps with each row's
//! own interval); [`Log::timing`] reports the rows whose time does not advance and the gaps, each
//! with its line in the file.

pub mod bag;

pub use bag::{is_mcap, JOINT_STATE};

mod container;
mod join;
mod layout;
mod text;

pub use layout::{Columns, Delimiter, Header, Layout, Signal, Time, TimeUnit, MAX_COLUMNS};

/// The largest log file read \[bytes\]: a robot's log is far larger than a URDF or a scenario
/// (ten minutes at 1 kHz of a 7-joint arm is about 250 MB of text).
pub const MAX_LOG_BYTES: u64 = 1 << 30;

/// The bytes of the log file at `path`, refused (without reading on) beyond [`MAX_LOG_BYTES`].
pub fn read_file(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let file = std::fs::File::open(path)?;
    // Sized once from the file's length (a buffer grown by doubling holds up to twice it).
    let size = file
        .metadata()
        .map_or(0, |m| m.len())
        .min(MAX_LOG_BYTES + 1);
    let mut bytes = Vec::with_capacity(size as usize + 1);
    file.take(MAX_LOG_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_LOG_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {} GiB", MAX_LOG_BYTES >> 30),
        ));
    }
    Ok(bytes)
}

/// A log read from text, column-major (`q[j][i]` is joint `j` at row `i`).
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// Time \[s\]: as logged when in seconds; from the first row when logged in ms, us or ns
    /// (a robot's clock often counts from the epoch, where f64 seconds lose the nanoseconds).
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<Vec<f64>>,
    /// Velocities, if the log has them.
    pub qd: Option<Vec<Vec<f64>>>,
    /// The torque applied from each row to the next.
    pub tau: Vec<Vec<f64>>,
    /// Each row's place in the file (1 is the first): its line in a text log, its message
    /// number on the topic in a bag.
    pub lines: Vec<usize>,
    /// What [`Log::lines`] count: "line" or "message".
    pub row: &'static str,
}

/// A log that could not be read, naming the file, the row or column and the problem.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogError(pub String);

impl std::fmt::Display for LogError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for LogError {}

impl Log {
    /// Reads a log from a file's bytes: an MCAP bag ([`Log::from_mcap`]) if they start as one,
    /// else text ([`Log::read`]).
    pub fn open(
        name: &str,
        bytes: &[u8],
        joints: &[String],
        layout: &Layout,
    ) -> Result<Self, LogError> {
        if is_mcap(bytes) {
            return Log::from_mcap(name, bytes, joints, layout);
        }
        let text = std::str::from_utf8(bytes).map_err(|e| {
            LogError(format!(
                "{name}: neither an MCAP bag nor UTF-8 text (byte {} is not)",
                e.valid_up_to()
            ))
        })?;
        Log::read(name, text, joints, layout)
    }

    /// Reads one log from the bytes of its files `(name, bytes)`: one file as [`Log::open`]
    /// reads it, several as text files of one loop joined on time ([`Log::read_files`]).
    pub fn open_files(
        files: &[(String, Vec<u8>)],
        joints: &[String],
        layout: &Layout,
    ) -> Result<Self, LogError> {
        if let [(name, bytes)] = files {
            return Log::open(name, bytes, joints, layout);
        }
        let mut texts = Vec::new();
        for (name, bytes) in files {
            if is_mcap(bytes) {
                return Err(LogError(format!(
                    "{name}: a bag is a log of its own; several files of one log are text files joined on time"
                )));
            }
            let text = std::str::from_utf8(bytes)
                .map_err(|_| LogError(format!("{name}: not UTF-8 text")))?;
            texts.push((name.as_str(), text));
        }
        Log::read_files(&texts, joints, layout)
    }

    /// What every log must be: two rows, and a time that advances somewhere.
    fn check(&self, fail: &dyn Fn(String) -> LogError) -> Result<(), LogError> {
        if self.t.len() < 2 {
            return Err(fail("needs at least two rows".into()));
        }
        if !self.t.windows(2).any(|w| w[1] > w[0]) {
            return Err(fail("the log's time never increases".into()));
        }
        // Two rows with every value finite: else every row would be skipped, and an empty
        // result is no answer.
        let finite = |i: usize| {
            let signals = self
                .q
                .iter()
                .chain(&self.tau)
                .chain(self.qd.iter().flatten());
            self.t[i].is_finite() && signals.into_iter().all(|x| x[i].is_finite())
        };
        let usable = (0..self.len()).filter(|&i| finite(i)).take(2).count();
        if usable < 2 {
            let bad = (0..self.len()).find(|&i| !finite(i)).unwrap_or(0);
            return Err(fail(format!(
                "fewer than two rows with every value finite (the first bad one: {} {}): \
                 every row would be skipped",
                self.row,
                self.lines.get(bad).copied().unwrap_or(bad + 1)
            )));
        }
        Ok(())
    }

    /// Each joint's velocity per row: the log's, or central differences of the positions
    /// (one-sided at the ends; 0 where the times do not increase).
    pub fn velocities(&self) -> Vec<Vec<f64>> {
        if let Some(qd) = &self.qd {
            return qd.clone();
        }
        let (t, n) = (&self.t, self.len());
        let rate = |q: &Vec<f64>, i: usize| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let dt = t[b] - t[a];
            if dt > 0.0 {
                (q[b] - q[a]) / dt
            } else {
                0.0
            }
        };
        self.q
            .iter()
            .map(|q| (0..n).map(|i| rate(q, i)).collect())
            .collect()
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// What is odd about the log's timing, a line each (at most `max`, then how many more):
    /// rows whose time does not advance (a duplicate or a step back; the estimator skips them)
    /// and gaps of more than five median intervals, each with its line in the file (or its
    /// message in a bag).
    pub fn timing(&self, max: usize) -> Vec<String> {
        let mut dt: Vec<f64> = self
            .t
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .collect();
        dt.sort_by(f64::total_cmp);
        let median = dt.get(dt.len() / 2).copied().unwrap_or(0.0);
        let mut out = Vec::new();
        let line_of = |i: usize| {
            format!(
                "{} {}",
                self.row,
                self.lines.get(i).copied().unwrap_or(i + 1)
            )
        };
        // The last finite time before each row (a NaN or infinite time is no clock to compare
        // the next row with).
        let mut before: Option<f64> = None;
        for i in 0..self.t.len() {
            let line = line_of(i);
            if !self.t[i].is_finite() {
                out.push(format!(
                    "{line}: t = {} is not a time (the row is skipped)",
                    self.t[i]
                ));
                continue;
            }
            let Some(previous) = before.replace(self.t[i]) else {
                continue;
            };
            let d = self.t[i] - previous;
            if d <= 0.0 {
                let what = if d == 0.0 {
                    "repeats"
                } else {
                    "goes back from"
                };
                out.push(format!(
                    "{line}: t = {} s {what} the previous row's {} s (the row is skipped)",
                    seconds(self.t[i]),
                    seconds(previous)
                ));
            } else if median > 0.0 && d > 5.0 * median {
                out.push(format!(
                    "{line}: a gap of {d:.4e} s after t = {} s ({:.1} median intervals)",
                    seconds(previous),
                    d / median
                ));
            }
        }
        if out.len() > max {
            let more = out.len() - max;
            out.truncate(max);
            out.push(format!("... and {more} more"));
        }
        out
    }
}

/// A time for people: to the nanosecond, without trailing zeros.
fn seconds(t: f64) -> String {
    let s = format!("{t:.9}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    const COMMAS: &str = "t,q1,q2,tau1,tau2\n0,0.1,0.2,1,2\n0.001,0.11,0.21,1.5,2.5\n";

    fn joints(n: usize) -> Vec<String> {
        (1..=n).map(|j| format!("joint_{j}")).collect()
    }

    #[test]
    fn the_delimiter_is_the_headers() {
        assert_eq!(Delimiter::sniff("t,q1,q2"), Delimiter::Byte(b','));
        assert_eq!(Delimiter::sniff("t;q1;q2"), Delimiter::Byte(b';'));
        assert_eq!(Delimiter::sniff("t\tq1\tq2"), Delimiter::Byte(b'\t'));
        assert_eq!(Delimiter::sniff("t|q1|q2"), Delimiter::Byte(b'|'));
        assert_eq!(Delimiter::sniff("  t    q1   q2 "), Delimiter::Spaces);
        // Most wins: a semicolon log whose names hold a comma.
        assert_eq!(
            Delimiter::sniff("t;q,1;q,2;tau1;tau2"),
            Delimiter::Byte(b';')
        );
        assert_eq!(Delimiter::sniff("t"), Delimiter::Byte(b','));
    }

    /// The same log with semicolons, tabs, `|` or aligned columns (and a CRLF or a blank line)
    /// reads as the comma one.
    #[test]
    fn a_log_reads_the_same_whatever_its_delimiter() {
        let want = Log::from_csv("log", COMMAS, 2).unwrap();
        assert_eq!(want.tau[1], [2.0, 2.5]);
        assert_eq!(want.lines, [2, 3]);
        for text in [
            COMMAS.replace(',', ";"),
            COMMAS.replace(',', "\t"),
            COMMAS.replace(',', " | "),
            COMMAS.replace(',', "   ").replace('\n', "\r\n"),
        ] {
            assert_eq!(
                Log::from_csv("log", &text, 2).as_ref(),
                Ok(&want),
                "{text:?}"
            );
        }
        let blank = COMMAS.replace(',', " ").replace("\n0.001", "\n\n0.001");
        assert_eq!(Log::from_csv("log", &blank, 2).unwrap().lines, [2, 4]);
    }

    /// A missing column names what the header has, and how it was split; a bad number its line
    /// in the file (blank lines counted).
    #[test]
    fn errors_show_the_header_as_read_and_the_files_line() {
        let e = Log::from_csv("log.csv", "time;pos1;pos2\n0;1;2\n1;1;2\n", 2).unwrap_err();
        assert_eq!(
            e.0,
            "log.csv: no column `t` (the log needs t, q1..q2, tau1..tau2, or a layout naming its \
             columns; its header, split at semicolons, has 3 columns: time, pos1, pos2)"
        );
        let text = COMMAS.replace("\n0.001,0.11", "\n\n0.001,x");
        let e = Log::from_csv("log.csv", &text, 2).unwrap_err();
        assert_eq!(e.0, "log.csv: line 4, column `q1`: `x` is not a number");
    }

    /// A robot's own names by pattern (0-based numbers, or the arm's joint names), a motor
    /// current times a torque constant, time in ms from an epoch, read as the default layout's.
    #[test]
    fn a_layout_maps_a_robots_columns_onto_the_signals() {
        let want = Log::from_csv("log", COMMAS, 2).unwrap();
        let robot = "stamp_ms;pos_0;pos_1;cur_0;cur_1;temp\n\
                     1734000000000;0.1;0.2;10;20;40\n\
                     1734000000001;0.11;0.21;15;25;40\n";
        let layout =
            Layout::from_spec("t=stamp_ms, t_unit=ms, q=pos_*, tau=cur_*, tau_scale=0.1").unwrap();
        let got = Log::read("log", robot, &joints(2), &layout).unwrap();
        assert_eq!(got.q, want.q);
        assert_eq!(got.t, [0.0, 1e-3]);
        for (a, b) in got.tau.iter().flatten().zip(want.tau.iter().flatten()) {
            assert!((a - b).abs() < 1e-15, "{a} {b}");
        }
        // By joint name, in the arm's order whatever the file's; a scale per joint.
        let named =
            "t,tau_elbow,tau_shoulder,q_shoulder,q_elbow\n0,2,1,0.1,0.2\n0.001,2.5,1.5,0.11,0.21\n";
        let arm = vec!["shoulder".to_string(), "elbow".to_string()];
        let layout =
            Layout::from_toml("q = \"q_*\"\ntau = { columns = \"tau_*\", scale = [1.0, 1.0] }")
                .unwrap();
        assert_eq!(Log::read("log", named, &arm, &layout).unwrap(), want);
    }

    /// No header: columns by number, time from a rate; the first line of numbers is data.
    #[test]
    fn a_log_without_a_header_is_read_by_column_number() {
        let want = Log::from_csv("log", COMMAS, 2).unwrap();
        let bare = "0.1 0.2 1 2\n0.11 0.21 1.5 2.5\n";
        let layout = Layout::from_spec("rate=1000, q=1..2, tau=3..4").unwrap();
        let got = Log::read("log", bare, &joints(2), &layout).unwrap();
        assert_eq!(
            (got.q.clone(), got.tau.clone()),
            (want.q.clone(), want.tau.clone())
        );
        assert_eq!(got.t, [0.0, 1e-3]);
        assert_eq!(got.lines, [1, 2]);
        // The default layout says what to do.
        let e = Log::read("log", bare, &joints(2), &Layout::default()).unwrap_err();
        assert!(
            e.0.contains("it has no header and 4 columns split at spaces")
                && e.0.contains("--columns"),
            "{e}"
        );
        let e = Log::read(
            "log",
            bare,
            &joints(2),
            &Layout::from_spec("rate=1000, q=pos_*, tau=3..4").unwrap(),
        )
        .unwrap_err();
        assert!(e.0.contains("the pattern `pos_*` needs a header"), "{e}");
    }

    /// Bad layouts are named by key; a pattern that matches the wrong number of columns lists
    /// what it matched.
    #[test]
    fn a_bad_layout_names_its_key() {
        let e = |s: &str| Layout::from_spec(s).unwrap_err();
        assert!(e("q=pos_*, volts=3").contains("unknown key `volts`"));
        assert!(e("t=time, rate=500").contains("both given"));
        assert!(e("t_unit=hours").contains("`hours` is no time unit"));
        assert!(e("q=0..3").contains("numbered from 1"));
        assert!(e("q=a*b*").contains("one `*`"));
        assert!(e("rate=-1").contains("`rate`"));
        assert!(e("q").contains("key=value"));
        assert!(Layout::from_toml("q = [1, \"a\"]")
            .unwrap_err()
            .contains("not both"));
        let text = "t,pos_1,pos_2,pos_3,tau1,tau2\n0,0,0,0,0,0\n1,0,0,0,0,0\n";
        let layout = Layout::from_spec("q=pos_*").unwrap();
        let err = Log::read("log", text, &joints(2), &layout).unwrap_err();
        assert_eq!(
            err.0,
            "log: `q`: the pattern `pos_*` matches 3 columns (pos_1, pos_2, pos_3), the arm has 2 joints"
        );
        assert!(e("tau_scale=1 x").contains("`tau_scale`: expected a finite number"));
        let three = Layout::from_spec("tau_scale=1 2 3").unwrap();
        let err = Log::read("log", COMMAS, &joints(2), &three).unwrap_err();
        assert!(
            err.0
                .contains("`tau_scale` has 3 values: give one, or one per joint (2)"),
            "{err}"
        );
    }

    /// Timestamps that repeat or go back, and gaps, are reported with their lines.
    #[test]
    fn odd_timing_is_reported_with_its_line() {
        let text = "t,q1,tau1\n0,0,0\n0.001,0,0\n0.001,0,0\n0.002,0,0\n0.0015,0,0\n0.003,0,0\n0.05,0,0\n0.051,0,0\n";
        let log = Log::from_csv("log", text, 1).unwrap();
        assert_eq!(
            log.timing(10),
            [
                "line 4: t = 0.001 s repeats the previous row's 0.001 s (the row is skipped)",
                "line 6: t = 0.0015 s goes back from the previous row's 0.002 s (the row is skipped)",
                "line 8: a gap of 4.7000e-2 s after t = 0.003 s (47.0 median intervals)",
            ]
        );
        assert_eq!(log.timing(1)[1], "... and 2 more");
        assert!(Log::from_csv("log", COMMAS, 2)
            .unwrap()
            .timing(10)
            .is_empty());
    }

    /// A robot that writes one file per signal from one loop: the files are joined on their
    /// time column; other lengths, times or a name in two files are named errors.
    #[test]
    fn files_of_one_signal_each_are_joined_on_time() {
        let want = Log::from_csv("log", COMMAS, 2).unwrap();
        let q = (
            "q.csv".to_string(),
            "t;q1;q2\n0;0.1;0.2\n0.001;0.11;0.21\n".to_string(),
        );
        let tau = (
            "tau.csv".to_string(),
            "t,tau1,tau2\n0,1,2\n0.001,1.5,2.5\n".to_string(),
        );
        let got =
            Log::read_files(&[q.clone(), tau.clone()], &joints(2), &Layout::default()).unwrap();
        assert_eq!(got, want);
        let shifted = (
            "tau.csv".to_string(),
            "t,tau1,tau2\n0,1,2\n0.002,1.5,2.5\n".to_string(),
        );
        let e = Log::read_files(&[q.clone(), shifted], &joints(2), &Layout::default()).unwrap_err();
        assert_eq!(
            e.0,
            "tau.csv: line 3: t = 0.002, but q.csv has t = 0.001 on its line 3: joined files have \
             the same times row for row"
        );
        let short = ("tau.csv".to_string(), "t,tau1,tau2\n0,1,2\n".to_string());
        let e = Log::read_files(&[q.clone(), short], &joints(2), &Layout::default()).unwrap_err();
        assert!(e.0.contains("it has 1 rows, q.csv has 2"), "{e}");
        let twice = ("more.csv".to_string(), "t,q1\n0,0\n0.001,0\n".to_string());
        let e = Log::read_files(&[q, tau, twice], &joints(2), &Layout::default()).unwrap_err();
        assert!(
            e.0.contains("column `q1` is also in an earlier file"),
            "{e}"
        );
    }
}
