//! ROS 2 bags: `sensor_msgs/msg/JointState` messages from an MCAP file (read by
//! [`container`](super::container), zstd-compressed chunks included, every declared size
//! checked first; the `cdr` crate decodes each message).
//!
//! The arm's joints are matched by name in each message, so a message may list them in any
//! order and carry other joints (a gripper's); a message with none of the arm's joints (another
//! publisher on the topic) is skipped, one with some but not all is an error. Time is the
//! message header's stamp (the bag's log time where a stamp is zero), from the first message, in
//! integer nanoseconds. `position` is `q`, `effort` is `tau` (required), `velocity` is `q'` when
//! every message has it.

use std::collections::BTreeSet;

use serde::Deserialize;

use super::container;
use super::layout::per_joint;
use super::{Layout, Log, LogError};

/// The message type read.
pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";

/// Whether `bytes` are an MCAP file.
pub fn is_mcap(bytes: &[u8]) -> bool {
    bytes.starts_with(container::MAGIC)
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
        let bag =
            container::read(bytes).map_err(|e| fail(format!("not a readable MCAP bag: {e}")))?;
        let is_joint_state =
            |c: &container::Channel| c.schema == JOINT_STATE && c.encoding == "cdr";
        let mut topics = BTreeSet::new();
        let mut others = BTreeSet::new();
        for m in &bag.messages {
            let c = &bag.channels[&m.channel];
            if is_joint_state(c) {
                topics.insert(c.topic.clone());
            } else {
                others.insert(c.topic.clone());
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
        let on_topic: Vec<&container::Message> = bag
            .messages
            .iter()
            .filter(|m| {
                let c = &bag.channels[&m.channel];
                is_joint_state(c) && c.topic == topic
            })
            .collect();
        let n = on_topic.len();
        let mut log = Log {
            t: Vec::with_capacity(n),
            q: crate::columns(dof, n),
            qd: Some(crate::columns(dof, n)),
            tau: crate::columns(dof, n),
            lines: Vec::with_capacity(n),
            row: "message",
        };
        let mut t0 = None;
        let mut skipped = 0;
        for (i, m) in on_topic.into_iter().enumerate() {
            let number = i + 1;
            let at = |e: String| fail(format!("message {number} on `{topic}`: {e}"));
            let data = bag.data(m);
            // Every length field is checked against the message's bytes first: the decoder
            // would allocate what a field declares before reading it.
            fits(data).map_err(|e| at(format!("not a JointState: {e}")))?;
            let js: JointState =
                cdr::deserialize(data).map_err(|e| at(format!("not a JointState: {e}")))?;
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
            for (field, v) in [("position", &js.position), ("effort", &js.effort)] {
                if v.is_empty() && field == "effort" {
                    return Err(at(
                        "no `effort`: the estimators need the torque each joint applied".into(),
                    ));
                }
                if v.len() != js.name.len() {
                    return Err(at(format!(
                        "`{field}` has {} values for {} names",
                        v.len(),
                        js.name.len()
                    )));
                }
            }
            if !js.velocity.is_empty() && js.velocity.len() != js.name.len() {
                return Err(at(format!(
                    "`velocity` has {} values for {} names",
                    js.velocity.len(),
                    js.name.len()
                )));
            }
            let stamp =
                i64::from(js.header.stamp.sec) * 1_000_000_000 + i64::from(js.header.stamp.nanosec);
            let ns = if stamp == 0 {
                i64::try_from(m.log_time).unwrap_or(i64::MAX)
            } else {
                stamp
            };
            let t0 = *t0.get_or_insert(ns);
            log.t.push(ns.saturating_sub(t0) as f64 * 1e-9);
            log.lines.push(number);
            for (j, &k) in index.iter().enumerate() {
                log.q[j].push(js.position[k] * q_scale[j] + q_offset[j]);
                log.tau[j].push(js.effort[k] * tau_scale[j] + tau_offset[j]);
            }
            // q' is read when every message has it.
            if js.velocity.is_empty() {
                log.qd = None;
            } else if let Some(v) = &mut log.qd {
                for (j, &k) in index.iter().enumerate() {
                    v[j].push(js.velocity[k] * dq_scale[j] + dq_offset[j]);
                }
            }
        }
        if log.t.is_empty() {
            return Err(fail(format!(
                "none of the {skipped} messages on `{topic}` names a joint of the arm ({})",
                joints.join(", ")
            )));
        }
        log.check(&fail)?;
        Ok(log)
    }
}

/// Whether every length in a CDR `JointState` fits in its `data`: the header's `frame_id`, the
/// `name` strings and the three `float64[]`, each count against the bytes left (CDR aligns each
/// field to its size, counted after the 4-byte encapsulation header).
fn fits(data: &[u8]) -> Result<(), String> {
    struct Cursor<'a> {
        body: &'a [u8],
        at: usize,
        little: bool,
    }
    impl Cursor<'_> {
        fn align(&mut self, n: usize) {
            self.at = self.at.div_ceil(n) * n;
        }
        fn left(&self) -> usize {
            self.body.len().saturating_sub(self.at)
        }
        fn skip(&mut self, n: u64, what: &str) -> Result<(), String> {
            if n > self.left() as u64 {
                return Err(format!(
                    "`{what}` declares {n} bytes, {} are left in the message",
                    self.left()
                ));
            }
            self.at += n as usize;
            Ok(())
        }
        fn count(&mut self, what: &str) -> Result<u64, String> {
            self.align(4);
            let bytes: [u8; 4] = self
                .body
                .get(self.at..self.at + 4)
                .and_then(|b| b.try_into().ok())
                .ok_or_else(|| format!("the message ends before `{what}`"))?;
            self.at += 4;
            Ok(u64::from(if self.little {
                u32::from_le_bytes(bytes)
            } else {
                u32::from_be_bytes(bytes)
            }))
        }
        fn string(&mut self, what: &str) -> Result<(), String> {
            let n = self.count(what)?;
            self.skip(n, what)
        }
        fn floats(&mut self, what: &str) -> Result<(), String> {
            let n = self.count(what)?;
            if n > 0 {
                self.align(8);
            }
            self.skip(n.saturating_mul(8), what)
        }
    }
    let (head, body) = data
        .split_at_checked(4)
        .ok_or("shorter than its encapsulation header")?;
    let mut c = Cursor {
        body,
        at: 0,
        little: head[1] & 1 == 1,
    };
    c.skip(8, "header.stamp")?;
    c.string("header.frame_id")?;
    let names = c.count("name")?;
    if names > c.left() as u64 / 4 {
        return Err(format!(
            "`name` declares {names} names, {} bytes are left in the message",
            c.left()
        ));
    }
    for _ in 0..names {
        c.string("name")?;
    }
    for field in ["position", "velocity", "effort"] {
        c.floats(field)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Out {
        stamp: (i32, u32),
        frame_id: String,
        name: Vec<String>,
        position: Vec<f64>,
        velocity: Vec<f64>,
        effort: Vec<f64>,
    }

    fn message(little: bool) -> Vec<u8> {
        let m = Out {
            stamp: (3, 5),
            frame_id: "base".into(),
            name: vec!["joint_1".into(), "j2".into(), "gripper_x".into()],
            position: vec![0.1, 0.2, 0.3],
            velocity: vec![],
            effort: vec![1.0, 2.0, 3.0],
        };
        if little {
            cdr::serialize::<_, _, cdr::CdrLe>(&m, cdr::Infinite).unwrap()
        } else {
            cdr::serialize::<_, _, cdr::CdrBe>(&m, cdr::Infinite).unwrap()
        }
    }

    /// The offset of the `u32` after `n` bytes of payload (4 for the encapsulation header).
    fn put(bytes: &mut [u8], at: usize, value: u32, little: bool) {
        let b = if little {
            value.to_le_bytes()
        } else {
            value.to_be_bytes()
        };
        bytes[4 + at..4 + at + 4].copy_from_slice(&b);
    }

    #[test]
    fn a_length_beyond_the_message_is_refused_before_it_is_allocated() {
        for little in [true, false] {
            let good = message(little);
            fits(&good).unwrap();
            let js: JointState = cdr::deserialize(&good).unwrap();
            assert_eq!(
                (js.name.len(), js.effort[2], js.velocity.len()),
                (3, 3.0, 0)
            );
            // frame_id's length (after the 8-byte stamp), the name count (after "base\0"),
            // the first name's length: each near 2^32.
            for (at, what) in [(8, "header.frame_id"), (20, "name"), (24, "name")] {
                for huge in [u32::MAX, u32::MAX - 3, 1 << 31, good.len() as u32] {
                    let mut bad = good.clone();
                    put(&mut bad, at, huge, little);
                    let e = fits(&bad).unwrap_err();
                    assert!(
                        e.contains(&format!("`{what}` declares")),
                        "{what} = {huge}: {e}"
                    );
                }
            }
            // Cut anywhere: refused, never a panic.
            for n in 0..good.len() {
                assert!(fits(&good[..n]).is_err(), "cut at {n}");
            }
        }
    }
}
