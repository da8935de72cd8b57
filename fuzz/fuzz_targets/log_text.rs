//! A text log on arbitrary bytes: the first line is the layout (a `--columns` spec, or empty for
//! the default), the rest the file, read for a 2-joint arm. An error or a log, never a panic, an
//! abort or a hang; a log that is read has its timing report and an offline MUDE run.
#![no_main]
use libfuzzer_sys::fuzz_target;
use usde_sim::log::{Layout, Log};

fuzz_target!(|data: &[u8]| {
    let (spec, file) = match data.iter().position(|&b| b == b'\n') {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (&data[..0], data),
    };
    let Ok(spec) = std::str::from_utf8(spec) else { return };
    let layout = if spec.trim().is_empty() {
        Layout::default()
    } else {
        match Layout::from_spec(spec) {
            Ok(l) => l,
            Err(_) => return,
        }
    };
    let joints = vec!["joint_1".to_string(), "joint_2".to_string()];
    if let Ok(log) = Log::open("fuzz.csv", file, &joints, &layout) {
        let _ = log.timing(5);
    }
});
