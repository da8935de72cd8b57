//! A ROS 2 bag on arbitrary bytes after MCAP's magic, read for a 2-joint arm: an error or a log,
//! never a panic, an abort, a hang or a decompression beyond the sizes the file declares.
#![no_main]
use libfuzzer_sys::fuzz_target;
use usde_sim::log::{Layout, Log};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

fuzz_target!(|data: &[u8]| {
    let bytes = if data.starts_with(MAGIC) {
        data.to_vec()
    } else {
        [MAGIC, data].concat()
    };
    let joints = vec!["joint_1".to_string(), "joint_2".to_string()];
    if let Ok(log) = Log::open("fuzz.mcap", &bytes, &joints, &Layout::default()) {
        let _ = log.timing(5);
    }
});
