//! ROS 2 bags: `sensor_msgs/msg/JointState` messages from an MCAP file (the `mcap` crate reads
//! the container, zstd-compressed chunks included; the `cdr` crate decodes each message).
//!
//! The arm's joints are matched by name in each message, so a message may list them in any
//! order and carry other joints (a gripper's); a message with none of the arm's joints (another
//! publisher on the topic) is skipped, one with some but not all is an error. Time is the
//! message header's stamp (the bag's log time where a stamp is zero), from the first message, in
//! integer nanoseconds. `position` is `q`, `effort` is `tau` (required), `velocity` is `q'` when
//! every message has it.

use std::collections::BTreeSet;

use serde::Deserialize;

use super::layout::per_joint;
use super::{Layout, Log, LogError};

/// The message type read.
pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";

/// The first bytes of every MCAP file.
const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Whether `bytes` are an MCAP file.
pub fn is_mcap(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

#[derive(Deserialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}

#[derive(Deserialize)]
struct Header {
    stamp: Time,
    #[allow(dead_code)]
    frame_id: String,
}

/// `sensor_msgs/msg/JointState`, field for field.
#[derive(Deserialize)]
struct JointState {
    header: Header,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}

/// One message's row: its time [ns], its number on the topic, `q`, `q'` if any, `tau`.
type Row = (i64, usize, Vec<f64>, Option<Vec<f64>>, Vec<f64>);

impl Log {
    /// Reads the `JointState` messages of an MCAP bag for an arm whose joints are named
    /// `joints`. `layout.topic` chooses the topic when the bag has several; the layout's scales
    /// and offsets apply, and it may not name columns (a message's fields are its columns).
    pub fn from_mcap(
        name: &str,
        bytes: &[u8],
        joints: &[String],
        layout: &Layout,
    ) -> Result<Log, LogError> {
        let fail = |m: String| LogError(format!("{name}: {m}"));
        for (what, s) in [("q", &layout.q), ("dq", &layout.dq), ("tau", &layout.tau)] {
            if s.as_ref().is_some_and(|s| !s.columns.is_default()) {
                return Err(fail(format!(
                    "`{what}` names columns, but a bag's are its JointState fields (position, \
                     velocity, effort): give only scales, offsets and the topic"
                )));
            }
        }
        if layout.time.is_some() || layout.delimiter.is_some() {
            return Err(fail(
                "`t`, `t_unit`, `rate` and `delimiter` are for text logs; a bag's time is its \
                 messages' stamps"
                    .into(),
            ));
        }
        let stream = mcap::MessageStream::new(bytes)
            .map_err(|e| fail(format!("not a readable MCAP file: {e}")))?;
        let mut messages = Vec::new();
        let mut topics = BTreeSet::new();
        let mut others = BTreeSet::new();
        for m in stream {
            let m = m.map_err(|e| fail(format!("a damaged record: {e}")))?;
            let is_joint_state = m
                .channel
                .schema
                .as_ref()
                .is_some_and(|s| s.name == JOINT_STATE)
                && m.channel.message_encoding == "cdr";
            if is_joint_state {
                topics.insert(m.channel.topic.clone());
                messages.push(m);
            } else {
                others.insert(m.channel.topic.clone());
            }
        }
        let list = |s: &BTreeSet<String>| s.iter().cloned().collect::<Vec<_>>().join(", ");
        let topic =
            match (&layout.topic, topics.len()) {
                (Some(t), _) if topics.contains(t) => t.clone(),
                (Some(t), _) => {
                    return Err(fail(format!(
                    "`topic`: no {JOINT_STATE} (CDR) messages on `{t}`; the bag has them on: {}",
                    if topics.is_empty() { "no topic".into() } else { list(&topics) }
                )))
                }
                (None, 1) => topics.iter().next().cloned().unwrap_or_default(),
                (None, 0) => {
                    return Err(fail(format!(
                        "no {JOINT_STATE} (CDR) messages; its topics: {}",
                        if others.is_empty() {
                            "none".into()
                        } else {
                            list(&others)
                        }
                    )))
                }
                (None, _) => {
                    return Err(fail(format!(
                        "{JOINT_STATE} on several topics ({}): choose one with topic=NAME",
                        list(&topics)
                    )))
                }
            };
        let dof = joints.len();
        let mut rows: Vec<Row> = Vec::new();
        let mut skipped = 0;
        for (i, m) in messages
            .iter()
            .filter(|m| m.channel.topic == topic)
            .enumerate()
        {
            let number = i + 1;
            let at = |e: String| fail(format!("message {number} on `{topic}`: {e}"));
            let js: JointState =
                cdr::deserialize(&m.data).map_err(|e| at(format!("not a JointState: {e}")))?;
            let found: Vec<Option<usize>> = joints
                .iter()
                .map(|j| js.name.iter().position(|n| n == j))
                .collect();
            if found.iter().all(Option::is_none) {
                skipped += 1;
                continue;
            }
            let missing: Vec<&str> = joints
                .iter()
                .zip(&found)
                .filter(|(_, f)| f.is_none())
                .map(|(j, _)| j.as_str())
                .collect();
            if !missing.is_empty() {
                return Err(at(format!(
                    "it has joints {} but not {}",
                    js.name.join(", "),
                    missing.join(", ")
                )));
            }
            let index: Vec<usize> = found.into_iter().flatten().collect();
            let pick = |v: &[f64], field: &str| -> Result<Vec<f64>, LogError> {
                if v.len() != js.name.len() {
                    return Err(at(format!(
                        "`{field}` has {} values for {} names",
                        v.len(),
                        js.name.len()
                    )));
                }
                Ok(index.iter().map(|&k| v[k]).collect())
            };
            let q = pick(&js.position, "position")?;
            if js.effort.is_empty() {
                return Err(at(
                    "no `effort`: the estimators need the torque each joint applied".into(),
                ));
            }
            let tau = pick(&js.effort, "effort")?;
            let qd = if js.velocity.is_empty() {
                None
            } else {
                Some(pick(&js.velocity, "velocity")?)
            };
            let stamp =
                i64::from(js.header.stamp.sec) * 1_000_000_000 + i64::from(js.header.stamp.nanosec);
            let ns = if stamp == 0 {
                i64::try_from(m.log_time).unwrap_or(i64::MAX)
            } else {
                stamp
            };
            rows.push((ns, number, q, qd, tau));
        }
        if rows.is_empty() {
            return Err(fail(format!(
                "none of the {skipped} messages on `{topic}` names a joint of the arm ({})",
                joints.join(", ")
            )));
        }
        let scale =
            |s: &Option<super::Signal>, what: &str| -> Result<(Vec<f64>, Vec<f64>), LogError> {
                match s {
                    Some(s) => Ok((
                        per_joint(&format!("{what}_scale"), &s.scale, dof).map_err(&fail)?,
                        per_joint(&format!("{what}_offset"), &s.offset, dof).map_err(&fail)?,
                    )),
                    None => Ok((vec![1.0; dof], vec![0.0; dof])),
                }
            };
        let (q_scale, q_offset) = scale(&layout.q, "q")?;
        let (dq_scale, dq_offset) = scale(&layout.dq, "dq")?;
        let (tau_scale, tau_offset) = scale(&layout.tau, "tau")?;
        let with_velocity = rows.iter().all(|r| r.3.is_some());
        let t0 = rows[0].0;
        let mut log = Log {
            t: Vec::with_capacity(rows.len()),
            q: vec![Vec::with_capacity(rows.len()); dof],
            qd: with_velocity.then(|| vec![Vec::with_capacity(rows.len()); dof]),
            tau: vec![Vec::with_capacity(rows.len()); dof],
            lines: Vec::with_capacity(rows.len()),
            row: "message",
        };
        for (ns, number, q, qd, tau) in rows {
            log.t.push((ns - t0) as f64 * 1e-9);
            log.lines.push(number);
            for j in 0..dof {
                log.q[j].push(q[j] * q_scale[j] + q_offset[j]);
                log.tau[j].push(tau[j] * tau_scale[j] + tau_offset[j]);
                if let (Some(v), Some(qd)) = (&mut log.qd, &qd) {
                    v[j].push(qd[j] * dq_scale[j] + dq_offset[j]);
                }
            }
        }
        log.check(&fail)?;
        Ok(log)
    }
}
