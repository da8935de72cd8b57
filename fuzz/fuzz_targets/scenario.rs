//! The scenario loader on arbitrary text: an error or a scenario, never a panic, an abort or a
//! hang; a loaded scenario's budget check and work estimate never panic either.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(s) = usde_sim::Scenario::from_toml_with("fuzz.toml", text, &|_| Err("no files".into())) {
            let _ = s.check_budget(&usde_sim::Budget::default());
            let _ = s.work();
        }
    }
});
