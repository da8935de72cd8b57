//! Every front end opens an arm through `NamedArm`: the loop it builds carries the runaway
//! limits the file gives (twice its `<limit velocity>`), which `usde rt-bench` once left at the
//! defaults while C and Python used the file's; and gravity has one check.

use std::path::Path;

use usde_core::compose::Kind;
use usde_urdf::{named, NamedArm, Selection, UrdfArm, UrdfFriction};

#[test]
fn a_urdf_arm_s_loop_carries_the_file_s_runaway_limits() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/panda-like.urdf"
    ));
    let g = named::gravity(&[0.0, 0.0, -9.81]).unwrap();
    let arm = NamedArm::open(path, &Selection::default(), false, UrdfFriction::Auto, g).unwrap();
    let urdf = UrdfArm::open(path, &Selection::default(), false).unwrap();
    let limits = urdf.runaway_velocity_limits();
    assert_eq!(arm.velocity_limits.as_deref(), Some(limits.as_slice()));
    let config = arm.config(Kind::Usde, 1e-3);
    assert_eq!(config.velocity_limits.as_deref(), Some(limits.as_slice()));
    assert_eq!(arm.names, urdf.joint_names);
    assert_eq!(arm.arm.dof(), urdf.dof());
    assert!(arm.urdf.is_some());
    // The file's limits are not the defaults (10 rad/s on every revolute joint).
    assert!(limits
        .iter()
        .any(|&l| l != usde_core::compose::defaults::RUNAWAY_VELOCITY_RAD_S));
    let scara = NamedArm::scara();
    assert_eq!(scara.config(Kind::Mude, 1e-3).velocity_limits, None);
}

#[test]
fn gravity_has_one_check() {
    for bad in [
        &[0.0, 0.0][..],
        &[0.0, f64::NAN, 1.0],
        &[1.0, 2.0, 3.0, 4.0],
    ] {
        let e = named::gravity(bad).unwrap_err();
        assert!(
            e.starts_with("must be 3 finite numbers [m/s^2], got"),
            "{e}"
        );
    }
    assert_eq!(named::gravity(&[0.0, 1.0, -9.81]).unwrap()[2], -9.81);
}
