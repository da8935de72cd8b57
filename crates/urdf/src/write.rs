//! A URDF file with an arm's dynamic model replaced, the rest of the file kept as it was
//! (comments, visuals, collisions, other links and joints, extensions):
//!
//! * each moving body's `<inertial>` goes on the joint's child link (in that link's frame, at
//!   the centre of mass, in the link's axes); the links held to it (fixed joints, locked joints)
//!   lose theirs, since the body already holds them;
//! * each arm joint's `<dynamics damping friction>` holds its viscous and Coulomb friction;
//! * each arm joint's rotor inertia goes in a Drake-style `<transmission>`, as Drake reads it:
//!   `<actuator><drake:rotor_inertia value="I"/><drake:gear_ratio value="G"/></actuator>`,
//!   reflected as `I G^2`. The joint's existing transmission (Drake's, or a ROS
//!   `SimpleTransmission` with its interfaces and reduction) gets it, keeping its gear ratio; a
//!   joint without one gets a new one of ratio 1. The `drake` namespace is declared on `<robot>`
//!   if the file does not declare it.
//! * a comment [`crate::IDENTIFIED_MARK`] just inside `<robot>` says the file's friction was
//!   measured: the default [`crate::UrdfFriction::Auto`] then uses it (and leaves out the
//!   `<dynamics>` of any other file, a simulator hint).

use usde_core::model::Link;

use crate::elements::{elements, inside, top, Element};
use crate::UrdfArm;

/// The model to write, per moving body and joint, root to tip.
#[derive(Debug, Clone, PartialEq)]
pub struct Dynamics<'a> {
    /// The bodies.
    pub links: &'a [Link],
    /// Viscous friction, `<dynamics damping>`.
    pub damping: &'a [f64],
    /// Coulomb friction, `<dynamics friction>`.
    pub friction: &'a [f64],
    /// Rotor inertia reflected to each joint.
    pub rotor_inertia: &'a [f64],
}

/// The indentation of the line `at` is on.
fn indent_at(text: &str, at: usize) -> String {
    let line = text[..at].rfind('\n').map_or(0, |i| i + 1);
    text[line..at]
        .chars()
        .take_while(|c| c.is_whitespace())
        .collect()
}

fn number(x: f64) -> String {
    // Shortest text that reads back as the same f64.
    let s = format!("{x:?}");
    if s == "-0.0" {
        "0.0".into()
    } else {
        s
    }
}

fn inertial(l: &Link, indent: &str) -> String {
    let i = &l.inertia;
    let c = &l.com;
    format!(
        "<inertial>\n{indent}  <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n{indent}  <mass value=\"{}\"/>\n{indent}  <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n{indent}</inertial>",
        number(c[0]),
        number(c[1]),
        number(c[2]),
        number(l.mass),
        number(i[(0, 0)]),
        number(i[(0, 1)]),
        number(i[(0, 2)]),
        number(i[(1, 1)]),
        number(i[(1, 2)]),
        number(i[(2, 2)]),
    )
}

/// Replaces (or inserts, or with `None` removes) the child `<tag>` of the element
/// `<parent name="name">` right under `<robot>` in `text`.
fn set_child(
    text: &mut String,
    parent: &str,
    name: &str,
    tag: &str,
    new: Option<&dyn Fn(&str) -> String>,
) -> Result<(), String> {
    let all = elements(text)?;
    let el = top(&all, parent, name).ok_or_else(|| format!("no <{parent} name=\"{name}\">"))?;
    let indent = indent_at(text, el.start);
    let inner = format!("{indent}  ");
    let kid = inside(&all, &el)
        .find(|e| e.depth == el.depth + 1 && e.tag == tag)
        .cloned();
    let (range, replaced) = match (el.empty, kid, new) {
        (true, _, None) => return Ok(()),
        // <link name="x"/>
        (true, _, Some(f)) => (
            el.start..el.end,
            format!(
                "{}>\n{inner}{}\n{indent}</{parent}>",
                text[el.start..el.end].trim_end_matches("/>").trim_end(),
                f(&inner)
            ),
        ),
        (false, Some(k), Some(f)) => (k.start..k.end, f(&indent_at(text, k.start))),
        // The element and its line.
        (false, Some(k), None) => {
            let line = text[..k.start]
                .rfind('\n')
                .unwrap_or(k.start)
                .max(el.open_end);
            (line..k.end, String::new())
        }
        (false, None, Some(f)) => {
            let before = text[..el.close].trim_end().len().max(el.open_end);
            (
                before..el.close,
                format!("\n{inner}{}\n{indent}", f(&inner)),
            )
        }
        (_, None, None) => return Ok(()),
    };
    text.replace_range(range, &replaced);
    Ok(())
}

/// `text` (the URDF `arm` was read from) with the arm's dynamics replaced by `model`.
pub fn with_dynamics(text: &str, arm: &UrdfArm, model: &Dynamics) -> Result<String, String> {
    let n = arm.dof();
    if [
        model.links.len(),
        model.damping.len(),
        model.friction.len(),
        model.rotor_inertia.len(),
    ]
    .iter()
    .any(|&l| l != n)
    {
        return Err(format!("the model has not one entry per arm joint ({n})"));
    }
    let mut out = text.to_string();
    for (b, members) in arm.body_links.iter().enumerate() {
        let link = &model.links[b];
        let make = |indent: &str| inertial(link, indent);
        set_child(&mut out, "link", &members[0], "inertial", Some(&make))?;
        for other in &members[1..] {
            set_child(&mut out, "link", other, "inertial", None)?;
        }
    }
    for (j, name) in arm.joint_names.iter().enumerate() {
        let (d, f) = (model.damping[j], model.friction[j]);
        let make = |_: &str| {
            format!(
                "<dynamics damping=\"{}\" friction=\"{}\"/>",
                number(d),
                number(f)
            )
        };
        set_child(&mut out, "joint", name, "dynamics", Some(&make))?;
    }
    // Rotor inertia: into the joint's existing transmission (Drake's or ROS's), or a new one.
    // Drake reflects `rotor_inertia gear_ratio^2` and reads no `<mechanicalReduction>`: a
    // transmission without `<drake:gear_ratio>` gets the reflected value itself (ratio 1).
    let mut added = String::new();
    for (j, name) in arm.joint_names.iter().enumerate() {
        let reflected = model.rotor_inertia[j];
        let all = elements(&out)?;
        match transmission_of(&all, name) {
            Some(t) => {
                let within: Vec<&Element> = inside(&all, &t).collect();
                let find = |tag: &str| within.iter().find(|e| e.tag == tag).copied();
                let rotor_tag = find("drake:rotor_inertia");
                if reflected <= 0.0 && rotor_tag.is_none() {
                    continue;
                }
                let ratio = find("drake:gear_ratio")
                    .and_then(|e| e.value.as_deref()?.trim().parse::<f64>().ok())
                    .unwrap_or(1.0);
                let tag = format!(
                    "<drake:rotor_inertia value=\"{}\"/>",
                    number(reflected / (ratio * ratio))
                );
                match (rotor_tag, find("actuator")) {
                    (Some(r), _) => out.replace_range(r.start..r.end, &tag),
                    (None, Some(a)) if !a.empty => {
                        let indent = indent_at(&out, a.close);
                        out.insert_str(a.close, &format!("  {tag}\n{indent}"));
                    }
                    _ => {
                        return Err(format!(
                            "joint `{name}`: its <transmission> has no <actuator> to hold the \
                             rotor inertia"
                        ))
                    }
                }
            }
            None if reflected > 0.0 => {
                added.push_str(&format!(
                    "  <transmission name=\"{}_rotor\">\n    <type>transmission_interface/SimpleTransmission</type>\n    <joint name=\"{}\"/>\n    <actuator name=\"{}_motor\">\n      <drake:rotor_inertia value=\"{}\"/>\n      <drake:gear_ratio value=\"1.0\"/>\n    </actuator>\n  </transmission>\n",
                    escape(name),
                    escape(name),
                    escape(name),
                    number(reflected)
                ));
            }
            None => {}
        }
    }
    let all = elements(&out)?;
    let root = all
        .first()
        .filter(|r| r.tag == "robot" && r.depth == 0)
        .cloned()
        .ok_or("its root element is not <robot>")?;
    if !added.is_empty() {
        out.insert_str(root.close, &added);
    }
    let drake = all.iter().any(|e| e.tag.starts_with("drake:")) || !added.is_empty();
    if drake && !root.keys.iter().any(|k| k == "xmlns:drake") {
        out.insert_str(
            root.start + "<robot".len(),
            " xmlns:drake=\"http://drake.mit.edu\"",
        );
    }
    if !crate::xml::identified(&out) {
        let open = out.find("<robot").ok_or("no <robot>")?;
        let at = open + out[open..].find('>').ok_or("no end to <robot>")? + 1;
        out.insert_str(at, &format!("\n  {}", crate::IDENTIFIED_MARK));
    }
    Ok(out)
}

/// The `<transmission>` of `joint` under `<robot>`: the one whose only `<joint>` it names (a
/// ROS `SimpleTransmission` with its `<hardwareInterface>` and `<mechanicalReduction>`, or a
/// Drake one). A transmission of several joints (a differential) is not one joint's.
fn transmission_of(all: &[Element], joint: &str) -> Option<Element> {
    all.iter()
        .filter(|t| t.depth == 1 && t.tag == "transmission")
        .find(|t| {
            let joints: Vec<&Element> = inside(all, t).filter(|e| e.tag == "joint").collect();
            joints.len() == 1 && joints[0].name.as_deref() == Some(joint)
        })
        .cloned()
}

/// `text` as an attribute value: `&`, `<`, `>` and quotes as entities.
fn escape(text: &str) -> String {
    quick_xml::escape::escape(text).into_owned()
}
