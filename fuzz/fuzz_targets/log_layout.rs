//! A log's layout on arbitrary text, as the one-line spec (`--columns`) and as TOML: an error or
//! a layout, never a panic, an abort or an allocation sized by a number in the text.
#![no_main]
use libfuzzer_sys::fuzz_target;
use usde_sim::log::Layout;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = Layout::from_spec(text);
        let _ = Layout::from_toml(text);
    }
});
