//! The C ABI called as C would call it: results, NULL handling, error messages, statuses,
//! dimension checks, and the step against the Rust loop.

use std::ffi::CString;
use std::ptr::{null, null_mut};

use usde_core::compose::Kind;
use usde_ffi::*;

mod common;
use common::{last_error, step};

fn config(kind: Kind) -> usde_controller_config {
    let estimator = kind.code();
    let mut cfg = std::mem::MaybeUninit::uninit();
    assert_eq!(
        unsafe { usde_controller_config_default(estimator, cfg.as_mut_ptr()) },
        usde_result::Ok
    );
    unsafe { cfg.assume_init() }
}

fn scara() -> *mut usde_arm {
    let mut arm = null_mut();
    assert_eq!(unsafe { usde_arm_new_scara(&mut arm) }, usde_result::Ok);
    arm
}

#[test]
fn null_pointers_and_bad_parameters_are_errors_with_messages() {
    assert_eq!(
        unsafe { usde_arm_new_scara(null_mut()) },
        usde_result::NullPointer
    );
    assert!(last_error().contains("`out` is NULL"), "{}", last_error());
    let arm = scara();
    let mut dof = 0;
    assert_eq!(unsafe { usde_arm_dof(arm, &mut dof) }, usde_result::Ok);
    assert_eq!(dof, 2);
    let mut cfg = config(Kind::Usde);
    cfg.k = -1.0;
    let ctl = common::built(arm, &cfg, usde_result::InvalidArgument);
    assert!(
        last_error().contains("`k` must be positive"),
        "{}",
        last_error()
    );
    assert!(ctl.is_null());
    cfg.k = 0.02;
    let limits = [1.0, 0.0];
    cfg.torque_limits = limits.as_ptr();
    let ctl = common::built(arm, &cfg, usde_result::InvalidArgument);
    assert!(last_error().contains("torque_limits"), "{}", last_error());
    assert!(ctl.is_null());
    let missing = CString::new("/no/such/arm.urdf").unwrap();
    let mut other = null_mut();
    assert_eq!(
        unsafe { usde_arm_new_urdf(missing.as_ptr(), null(), null(), &mut other) },
        usde_result::Urdf
    );
    assert!(
        last_error().contains("/no/such/arm.urdf"),
        "{}",
        last_error()
    );
    // A short buffer gets a truncated, NUL-terminated message and the full length back.
    let mut small = [1 as std::ffi::c_char; 8];
    let n = unsafe { usde_last_error(small.as_mut_ptr(), small.len()) };
    assert!(n > 8 && small[7] == 0);
    unsafe { usde_arm_free(arm) };
    unsafe { usde_arm_free(null_mut()) };
    unsafe { usde_controller_free(null_mut()) };
}

#[test]
fn a_step_through_the_abi_equals_the_rust_loop_bit_for_bit() {
    use usde_core::prelude::*;
    let arm = scara();
    let gains = [5.0, 5.0]; // the Rust loop's K (the default scales K by the inertia)
    let cfg = usde_controller_config {
        gains: gains.as_ptr(),
        ..config(Kind::Mude)
    };
    let ctl = common::built(arm, &cfg, usde_result::Ok);
    unsafe { usde_arm_free(arm) }; // the controller keeps its own copy
    let model = Scara::paper();
    let (k, eta) = (Matrix::<2>::identity() * 5.0, Matrix::<2>::identity());
    let lp = SampledLoop::new(
        Mude::new(0.02).unwrap(),
        MudeControl::new(k, eta).unwrap(),
        1e-3,
    )
    .unwrap();
    let mut state = lp.init_state(&model);
    let q_d = [0.5, -0.25];
    let zero = [0.0; 2];
    for n in 0..500 {
        let t = n as f64 * 1e-3;
        let mut q = [0.3 * t, -0.2 * t * t];
        let qd = [0.3, -0.4 * t];
        if n == 200 {
            q[0] = f64::INFINITY;
        }
        let mut tau = [0.0; 2];
        let mut status = common::no_status();
        let r = step(
            ctl,
            [Some(&q), Some(&qd), None],
            [Some(&q_d), Some(&zero), Some(&zero)],
            &mut tau,
            Some(&mut status),
        );
        assert_eq!(r, usde_result::Ok);
        let input = Input::new(Vector::from(q), Vector::from(qd), 1e-3);
        let out = lp.step(
            &model,
            &mut state,
            &input,
            &Reference::hold(Vector::from(q_d)),
        );
        assert_eq!(tau, [out.tau[0], out.tau[1]], "tick {n}");
        if n == 200 {
            assert_eq!(status.code, usde_status_code::NotFinite);
            assert_eq!((status.signal, status.joint), (usde_signal::Position, 0));
        } else {
            assert_eq!(status.code, usde_status_code::Ok);
        }
    }
    let mut est = [0.0; 2];
    assert_eq!(
        unsafe { usde_controller_estimate(ctl, est.as_mut_ptr()) },
        usde_result::Ok
    );
    assert_eq!(est, [state.memory.estimate[0], state.memory.estimate[1]]);
    // qd may be NULL only when the controller differentiates positions.
    let mut tau = [0.0; 2];
    let r = step(
        ctl,
        [Some(&q_d), None, None],
        [Some(&q_d), Some(&zero), Some(&zero)],
        &mut tau,
        None,
    );
    assert_eq!(r, usde_result::NullPointer);
    assert_eq!(unsafe { usde_controller_reset(ctl) }, usde_result::Ok);
    unsafe { usde_controller_free(ctl) };
}

#[test]
fn a_urdf_arm_loads_and_its_dynamics_match_the_core() {
    let path = CString::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/puma560.urdf"
    ))
    .unwrap();
    let mut arm = null_mut();
    assert_eq!(
        unsafe { usde_arm_new_urdf(path.as_ptr(), null(), null(), &mut arm) },
        usde_result::Ok
    );
    let mut dof = 0;
    unsafe { usde_arm_dof(arm, &mut dof) };
    assert_eq!(dof, 6);
    // The tip, if given, chooses the arm (here: the chain's own tip).
    let urdf = usde_urdf::UrdfArm::from_file(std::path::Path::new(path.to_str().unwrap())).unwrap();
    let tip = CString::new(urdf.tip.clone()).unwrap();
    let mut same = null_mut();
    assert_eq!(
        unsafe { usde_arm_new_urdf(path.as_ptr(), tip.as_ptr(), null(), &mut same) },
        usde_result::Ok
    );
    unsafe { usde_arm_free(same) };
    let wrong = CString::new("no_such_link").unwrap();
    let mut none = null_mut();
    assert_eq!(
        unsafe { usde_arm_new_urdf(path.as_ptr(), wrong.as_ptr(), null(), &mut none) },
        usde_result::Urdf
    );
    assert!(last_error().contains("tip link `no_such_link` does not exist"));
    // What an error echoes from its input is printed, not obeyed: a terminal escape and a NUL
    // in a name come back spelled out, and a 100 kB name is cut to a screen.
    for (name, shown) in [
        ("bad\u{1b}[31mred\u{7}", "bad\\u{1b}[31mred\\u{7}"),
        ("line\nbreak", "line break"),
    ] {
        let wrong = CString::new(name).unwrap();
        unsafe { usde_arm_new_urdf(path.as_ptr(), wrong.as_ptr(), null(), &mut none) };
        let e = last_error();
        assert!(
            e.contains(shown) && !e.chars().any(char::is_control),
            "{e:?}"
        );
    }
    let long = CString::new("x".repeat(100_000)).unwrap();
    unsafe { usde_arm_new_urdf(path.as_ptr(), long.as_ptr(), null(), &mut none) };
    let e = last_error();
    assert!(
        e.len() < 4000 && e.contains("more characters)"),
        "{}",
        e.len()
    );
    // A buffer too short is filled up to a character's boundary: valid UTF-8, a prefix.
    let accented = CString::new("épaule").unwrap();
    unsafe { usde_arm_new_urdf(path.as_ptr(), accented.as_ptr(), null(), &mut none) };
    let whole = last_error();
    let mid = whole.find('é').unwrap() + 1;
    let mut buf = vec![1 as std::ffi::c_char; mid + 1];
    let n = unsafe { usde_ffi::usde_last_error(buf.as_mut_ptr(), buf.len()) };
    assert_eq!(n, whole.len());
    let cut = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
    assert_eq!(cut.to_str().unwrap(), &whole[..mid - 1]);
    // A gravity that is not finite is the argument's fault, not a joint's.
    let g = [0.0, f64::NAN, -9.81];
    assert_eq!(
        unsafe { usde_arm_new_urdf(path.as_ptr(), null(), g.as_ptr(), &mut none) },
        usde_result::InvalidArgument
    );
    let e = last_error();
    assert!(
        e.contains("`gravity` must be 3 finite numbers") && !e.contains("joint"),
        "{e}"
    );
    // A root, a tip and a lock: the wrist's last joint held at 0.3 leaves five joints, whose
    // dynamics are the Rust loader's for the same selection.
    let sel = usde_urdf::Selection {
        root: None,
        tip: Some(urdf.tip.clone()),
        lock: vec![(urdf.joint_names[5].clone(), 0.3)],
    };
    let five =
        usde_urdf::UrdfArm::from_file_with(std::path::Path::new(path.to_str().unwrap()), &sel)
            .unwrap()
            .chain::<5>(nalgebra::Vector3::new(0.0, 0.0, -9.81))
            .unwrap();
    let names = [CString::new(urdf.joint_names[5].clone()).unwrap()];
    let name_ptrs = [names[0].as_ptr()];
    let mut held = null_mut();
    let r = unsafe {
        usde_arm_new_urdf_chain(
            path.as_ptr(),
            null(),
            tip.as_ptr(),
            name_ptrs.as_ptr(),
            [0.3].as_ptr(),
            1,
            false,
            0,
            null(),
            &mut held,
        )
    };
    assert_eq!(r, usde_result::Ok, "{}", last_error());
    // Strict, the published link 3 inertia of the Puma (the triangle inequality) is refused.
    let mut strict = null_mut();
    let r = unsafe {
        usde_arm_new_urdf_chain(
            path.as_ptr(),
            null(),
            null(),
            null(),
            null(),
            0,
            true,
            0,
            null(),
            &mut strict,
        )
    };
    assert_eq!(r, usde_result::Urdf);
    assert!(last_error().contains("link `link_3`") && last_error().contains("triangle"));
    let mut dof = 0;
    unsafe { usde_arm_dof(held, &mut dof) };
    assert_eq!(dof, 5);
    let q5 = [0.1, 0.2, 0.3, 0.4, 0.5];
    let (mut m5, mut c5, mut g5, mut t5) = ([0.0; 25], [0.0; 25], [0.0; 5], [0.0; 5]);
    let r = unsafe {
        usde_arm_dynamics(
            held,
            q5.as_ptr(),
            q5.as_ptr(),
            q5.as_ptr(),
            m5.as_mut_ptr(),
            c5.as_mut_ptr(),
            g5.as_mut_ptr(),
            t5.as_mut_ptr(),
        )
    };
    assert_eq!(r, usde_result::Ok);
    use usde_core::model::RobotModel;
    let expect = five.mass_matrix(&usde_core::Vector::<5>::from(q5));
    for i in 0..5 {
        for j in 0..5 {
            assert_eq!(m5[i * 5 + j], expect[(i, j)]);
        }
    }
    unsafe { usde_arm_free(held) };
    // A lock of a joint the file does not have is named.
    let ghost = [CString::new("ghost").unwrap()];
    let ghost_ptrs = [ghost[0].as_ptr()];
    let r = unsafe {
        usde_arm_new_urdf_chain(
            path.as_ptr(),
            null(),
            null(),
            ghost_ptrs.as_ptr(),
            [0.0].as_ptr(),
            1,
            false,
            0,
            null(),
            &mut held,
        )
    };
    assert_eq!(r, usde_result::Urdf);
    assert!(last_error().contains("lock: joint `ghost` does not exist"));
    let q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
    let qd = [0.1; 6];
    let qdd = [0.3; 6];
    let (mut m, mut tau) = ([0.0; 36], [0.0; 6]);
    let r = unsafe {
        usde_arm_dynamics(
            arm,
            q.as_ptr(),
            qd.as_ptr(),
            qdd.as_ptr(),
            m.as_mut_ptr(),
            null_mut(),
            null_mut(),
            tau.as_mut_ptr(),
        )
    };
    assert_eq!(r, usde_result::Ok);
    let chain = usde_urdf::UrdfArm::from_file(std::path::Path::new(path.to_str().unwrap()))
        .unwrap()
        .chain::<6>(nalgebra::Vector3::new(0.0, 0.0, -9.81))
        .unwrap();
    let v = |a: [f64; 6]| usde_core::Vector::<6>::from(a);
    // M qdd + C qd + G against the RNEA: the same to rounding.
    let expected = chain.rnea(&v(q), &v(qd), &v(qdd));
    let worst = (v(tau) - expected).amax();
    assert!(
        worst.is_finite() && worst < 1e-12 * expected.amax(),
        "{tau:?} vs {expected}"
    );
    let mass = chain.crba(&v(q));
    assert_eq!(m[6 + 2], mass[(1, 2)]);
    unsafe { usde_arm_free(arm) };
}

/// Enumerations cross the boundary as integers and are checked: a value that is none of the
/// enumeration's is refused, naming the field (it was undefined behaviour when the field had the
/// enum's type: `estimator = 17` crashed `usde_controller_new`).
#[test]
fn out_of_range_enumerations_are_refused_naming_the_field() {
    let mut cfg = std::mem::MaybeUninit::uninit();
    assert_eq!(
        unsafe { usde_controller_config_default(17, cfg.as_mut_ptr()) },
        usde_result::InvalidArgument
    );
    assert!(
        last_error().contains("`estimator` = 17"),
        "{}",
        last_error()
    );
    assert!(last_error().contains("4 (pd)"), "{}", last_error());
    let arm = scara();
    let try_new = |cfg: &usde_controller_config| {
        let mut ctl = null_mut();
        let r = unsafe { usde_controller_new(arm, cfg, &mut ctl) };
        unsafe { usde_controller_free(ctl) };
        r
    };
    let base = config(Kind::Ndo);
    assert_eq!(try_new(&base), usde_result::Ok);
    for (field, cfg) in [
        (
            "estimator",
            usde_controller_config {
                estimator: 17,
                ..base
            },
        ),
        (
            "on_reject",
            usde_controller_config {
                on_reject: 7,
                ..base
            },
        ),
        (
            "ndo_scheme",
            usde_controller_config {
                ndo_scheme: 9,
                ..base
            },
        ),
    ] {
        assert_eq!(try_new(&cfg), usde_result::InvalidArgument, "{field}");
        assert!(
            last_error().contains(&format!("`{field}`")),
            "{}",
            last_error()
        );
    }
    // Every kind's code builds, and the codes are the header's.
    for k in Kind::ALL {
        assert_eq!(try_new(&config(k)), usde_result::Ok, "{k}");
    }
    assert_eq!(Kind::Usde.code(), 0);
    assert_eq!(Kind::Pd.code(), 4);
    unsafe { usde_arm_free(arm) };
}

/// Parameters are named as C spells them: the config's `gains` and `period`.
#[test]
fn errors_name_the_config_fields() {
    let arm = scara();
    let gains = [5.0, -1.0];
    let too_fast = [5.0, 500.0];
    for (field, cfg) in [
        (
            "`gains`",
            usde_controller_config {
                gains: gains.as_ptr(),
                ..config(Kind::Mude)
            },
        ),
        (
            "`period`",
            usde_controller_config {
                period: 0.0,
                ..config(Kind::Mude)
            },
        ),
        (
            "`sigma`",
            usde_controller_config {
                sigma: f64::NAN,
                ..config(Kind::Ndo)
            },
        ),
        // A gain the 1 ms period cannot hold on the SCARA's 0.136 kg m^2 second joint.
        (
            "`gains` on joint `joint_2`",
            usde_controller_config {
                gains: too_fast.as_ptr(),
                ..config(Kind::Mude)
            },
        ),
    ] {
        let ctl = common::built(arm, &cfg, usde_result::InvalidArgument);
        assert!(last_error().contains(field), "{field}: {}", last_error());
        assert!(ctl.is_null(), "{field}: refused, nothing built");
    }
    unsafe { usde_arm_free(arm) };
}

/// A panic inside the library is caught at the boundary: the call returns
/// `USDE_RESULT_PANIC` and `usde_last_error` carries the panic's message.
#[test]
fn a_panic_is_caught_and_reported() {
    let r = usde_ffi::guarded_for_tests(|| panic!("index 9 out of range"));
    assert_eq!(r, usde_result::Panic);
    assert!(
        last_error().contains("a panic inside usde was caught"),
        "{}",
        last_error()
    );
    assert!(
        last_error().contains("index 9 out of range"),
        "{}",
        last_error()
    );
    assert_eq!(usde_ffi::guarded_for_tests(|| Ok(())), usde_result::Ok);
    let r = usde_ffi::guarded_for_tests(|| Err("refused".into()));
    assert_eq!(
        (r, last_error()),
        (usde_result::InvalidArgument, "refused".into())
    );
}

/// Absent reference derivatives are zeros, as Python's None: NULL `qd_d` and `qdd_d` give the
/// torque of explicit zeros, bit for bit.
#[test]
fn null_reference_derivatives_are_zeros() {
    let arm = scara();
    let cfg = config(Kind::Usde);
    let (mut a, mut b) = (null_mut(), null_mut());
    unsafe {
        assert_eq!(usde_controller_new(arm, &cfg, &mut a), usde_result::Ok);
        assert_eq!(usde_controller_new(arm, &cfg, &mut b), usde_result::Ok);
    }
    let (q, qd, q_d, zero) = ([0.1, -0.2], [0.3, 0.1], [0.5, 0.2], [0.0; 2]);
    for _ in 0..50 {
        let (mut ta, mut tb) = ([0.0; 2], [0.0; 2]);
        let ra = step(
            a,
            [Some(&q), Some(&qd), None],
            [Some(&q_d), None, None],
            &mut ta,
            None,
        );
        let rb = step(
            b,
            [Some(&q), Some(&qd), None],
            [Some(&q_d), Some(&zero), Some(&zero)],
            &mut tb,
            None,
        );
        assert_eq!((ra, rb), (usde_result::Ok, usde_result::Ok));
        assert_eq!(ta.map(f64::to_bits), tb.map(f64::to_bits));
        assert!(ta.iter().all(|t| t.is_finite() && *t != 0.0));
    }
    unsafe {
        usde_controller_free(a);
        usde_controller_free(b);
        usde_arm_free(arm);
    }
}

fn status_message(ctl: *const usde_controller) -> String {
    text(|buf, len| unsafe { usde_controller_status_message(ctl, buf, len) })
}

/// A rejected tick: the struct holds the 0-based joint for machines; the message names the
/// joint as the URDF does, in the words Python and the CLI use.
#[test]
fn a_rejected_tick_names_its_joint() {
    let path = CString::new(format!(
        "{}/../../models/puma560.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut arm = null_mut();
    assert_eq!(
        unsafe { usde_arm_new_urdf(path.as_ptr(), null(), null(), &mut arm) },
        usde_result::Ok
    );
    let ctl = common::built(arm, &config(Kind::Mude), usde_result::Ok);
    unsafe { usde_arm_free(arm) };
    assert_eq!(status_message(ctl), "ok");
    let (mut q, zero) = ([0.0; 6], [0.0; 6]);
    q[2] = f64::NAN;
    let mut tau = [0.0; 6];
    let mut status = common::no_status();
    let r = step(
        ctl,
        [Some(&q), Some(&zero), None],
        [Some(&zero), None, None],
        &mut tau,
        Some(&mut status),
    );
    assert_eq!(r, usde_result::Ok);
    assert_eq!(
        (status.code, status.signal, status.joint),
        (usde_status_code::NotFinite, usde_signal::Position, 2)
    );
    let message = status_message(ctl);
    assert_eq!(message, "q of joint `joint_3` is not finite");
    let mut short = [1 as std::ffi::c_char; 4];
    let n = unsafe { usde_controller_status_message(ctl, short.as_mut_ptr(), 4) };
    assert_eq!((n, short[3]), (message.len(), 0));
    assert_eq!(
        unsafe { usde_controller_status_message(null(), null_mut(), 0) },
        0
    );
    unsafe { usde_controller_free(ctl) };
}

/// The text a `usde_*_warnings` or `usde_*_message` call writes, through its snprintf-like
/// protocol.
fn text(write: impl Fn(*mut std::ffi::c_char, usize) -> usize) -> String {
    let n = write(null_mut(), 0);
    let mut buf = vec![0 as std::ffi::c_char; n + 1];
    write(buf.as_mut_ptr(), buf.len());
    unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

/// Issue 31 from C: a published URDF's friction is left out by default and said so
/// (`usde_arm_warnings`); taken with `USDE_URDF_FRICTION_USE`, a viscous slope beyond a joint's
/// K is capped with `usde_controller_warnings` naming the joint, or refused; the derived gains
/// are `usde_controller_gains`; a runaway carries its value and limit and latches.
#[test]
fn the_friction_source_the_friction_check_and_the_gains_from_c() {
    let path = CString::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/iiwa14-like.urdf"
    ))
    .unwrap();
    let open = |source: u32, out: &mut *mut usde_arm| unsafe {
        usde_arm_new_urdf_chain(
            path.as_ptr(),
            null(),
            null(),
            null(),
            null(),
            0,
            false,
            source,
            null(),
            out,
        )
    };
    let (mut auto, mut used, mut bad) = (null_mut(), null_mut(), null_mut());
    assert_eq!(open(0, &mut auto), usde_result::Ok);
    assert_eq!(open(1, &mut used), usde_result::Ok);
    assert_eq!(open(3, &mut bad), usde_result::InvalidArgument);
    assert!(
        last_error().contains("`urdf_friction` = 3"),
        "{}",
        last_error()
    );
    let note = text(|b, l| unsafe { usde_arm_warnings(auto, b, l) });
    assert!(
        note.contains("left out of the controllers' model"),
        "{note}"
    );
    assert_eq!(text(|b, l| unsafe { usde_arm_warnings(used, b, l) }), "");

    let ctl = common::built(auto, &config(Kind::Mude), usde_result::Ok);
    assert_eq!(
        text(|b, l| unsafe { usde_controller_warnings(ctl, b, l) }),
        ""
    );
    let mut k = [0.0; 7];
    assert_eq!(
        unsafe { usde_controller_gains(ctl, k.as_mut_ptr()) },
        usde_result::Ok
    );
    let (mut m, mut c, mut g, mut t) = ([0.0; 49], [0.0; 49], [0.0; 7], [0.0; 7]);
    let zero = [0.0; 7];
    unsafe {
        usde_arm_dynamics(
            auto,
            zero.as_ptr(),
            zero.as_ptr(),
            zero.as_ptr(),
            m.as_mut_ptr(),
            c.as_mut_ptr(),
            g.as_mut_ptr(),
            t.as_mut_ptr(),
        )
    };
    for j in 0..7 {
        assert_eq!(k[j], 40.0 * m[j * 7 + j], "joint {j}");
    }
    // A tracking error past pi/2: the runaway's status carries value and limit, and latches.
    let (mut tau, mut s) = ([0.0; 7], common::no_status());
    let far = [2.0; 7];
    for reference in [far, zero] {
        step(
            ctl,
            [Some(&zero), Some(&zero), None],
            [Some(&reference), None, None],
            &mut tau,
            Some(&mut s),
        );
        assert_eq!(s.code, usde_status_code::Runaway);
        assert_eq!((s.signal, s.joint), (usde_signal::TrackingError, 0));
        assert_eq!((s.value, s.limit), (2.0, std::f64::consts::FRAC_PI_2));
        assert_eq!(
            tau, zero,
            "the arm does not move: braking pushes on nothing"
        );
    }
    unsafe { usde_controller_free(ctl) };

    // Taken anyway: capped, with the joint named; or refused.
    let ctl = common::built(used, &config(Kind::Mude), usde_result::Ok);
    let warned = text(|b, l| unsafe { usde_controller_warnings(ctl, b, l) });
    assert!(
        warned.contains("friction of joint `iiwa_joint_7`"),
        "{warned}"
    );
    unsafe { usde_controller_free(ctl) };
    let refused = |cfg: usde_controller_config, words: &str| {
        let mut ctl = null_mut();
        let r = unsafe { usde_controller_new(used, &cfg, &mut ctl) };
        assert_eq!(r, usde_result::InvalidArgument);
        assert!(
            ctl.is_null() && last_error().contains(words),
            "{}",
            last_error()
        );
    };
    let mude = config(Kind::Mude);
    refused(
        usde_controller_config {
            friction_check: 1,
            ..mude
        },
        "largest stable one",
    );
    refused(
        usde_controller_config {
            on_runaway: 2,
            ..mude
        },
        "`on_runaway` = 2",
    );
    unsafe {
        usde_arm_free(auto);
        usde_arm_free(used);
    }
}
