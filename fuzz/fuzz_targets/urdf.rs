//! The URDF loader on arbitrary text: an error or an arm, never a panic, an abort or a stack
//! overflow; a loaded arm's chain is built for its joint count.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(arm) = usde_urdf::UrdfArm::from_urdf("fuzz.urdf", text) {
            let _ = arm.dyn_arm(nalgebra::Vector3::new(0.0, 0.0, -9.81));
        }
    }
});
