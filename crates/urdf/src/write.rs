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

/// Where an element named `name` (`<tag name="name" ...>`) starts and ends in `text` (the end
/// past its closing tag or its `/>`).
fn element(text: &str, tag: &str, name: &str) -> Option<(usize, usize)> {
    let mut from = 0;
    while let Some(at) = text[from..].find(&format!("<{tag}")) {
        let start = from + at;
        let after = &text[start + 1 + tag.len()..];
        from = start + 1;
        if !after.starts_with(|c: char| c.is_whitespace() || c == '>' || c == '/') {
            continue; // <linkage ...>
        }
        let open_end = start + text[start..].find('>')?;
        let open = &text[start..open_end];
        let named = ['"', '\''].iter().any(|q| {
            open.split_whitespace()
                .any(|w| w.trim_end_matches('/') == format!("name={q}{name}{q}"))
        });
        if !named {
            continue;
        }
        if open.ends_with('/') {
            return Some((start, open_end + 1));
        }
        let close = format!("</{tag}>");
        let end = open_end + text[open_end..].find(&close)? + close.len();
        return Some((start, end));
    }
    None
}

/// The first child element `<tag ...>...</tag>` or `<tag .../>` inside `inner`, as a range.
fn child(inner: &str, tag: &str) -> Option<(usize, usize)> {
    let mut from = 0;
    while let Some(at) = inner[from..].find(&format!("<{tag}")) {
        let start = from + at;
        let rest = &inner[start + 1 + tag.len()..];
        from = start + 1;
        if !rest.starts_with(|c: char| c.is_whitespace() || c == '>' || c == '/') {
            continue;
        }
        let open_end = start + inner[start..].find('>')?;
        if inner[..open_end].ends_with('/') {
            return Some((start, open_end + 1));
        }
        let close = format!("</{tag}>");
        let end = open_end + inner[open_end..].find(&close)? + close.len();
        return Some((start, end));
    }
    None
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
/// `<parent name="name">` in `text`.
fn set_child(
    text: &mut String,
    parent: &str,
    name: &str,
    tag: &str,
    new: Option<&dyn Fn(&str) -> String>,
) -> Result<(), String> {
    let (start, end) =
        element(text, parent, name).ok_or_else(|| format!("no <{parent} name=\"{name}\">"))?;
    let whole = text[start..end].to_string();
    let indent = indent_at(text, start);
    let inner = format!("{indent}  ");
    let replaced = if whole.ends_with("/>") && !whole.contains(&format!("</{parent}>")) {
        // <link name="x"/>
        match new {
            None => return Ok(()),
            Some(f) => format!(
                "{}>\n{inner}{}\n{indent}</{parent}>",
                whole.trim_end_matches("/>").trim_end(),
                f(&inner)
            ),
        }
    } else {
        match (child(&whole, tag), new) {
            (Some((a, b)), Some(f)) => {
                let own = indent_at(&whole, a);
                format!("{}{}{}", &whole[..a], f(&own), &whole[b..])
            }
            (Some((a, b)), None) => {
                // The element and its line.
                let line_start = whole[..a].rfind('\n').map_or(a, |i| i);
                format!("{}{}", &whole[..line_start], &whole[b..])
            }
            (None, Some(f)) => {
                let close = whole.rfind(&format!("</{parent}>")).unwrap_or(whole.len());
                let before = whole[..close].trim_end();
                format!(
                    "{before}\n{inner}{}\n{indent}{}",
                    f(&inner),
                    &whole[close..]
                )
            }
            (None, None) => return Ok(()),
        }
    };
    text.replace_range(start..end, &replaced);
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
        match transmission_of(&out, name) {
            Some((start, end))
                if reflected > 0.0 || out[start..end].contains("drake:rotor_inertia") =>
            {
                let block = out[start..end].to_string();
                let ratio = value_in(&block, "drake:gear_ratio").unwrap_or(1.0);
                let rotor = reflected / (ratio * ratio);
                let tag = format!("<drake:rotor_inertia value=\"{}\"/>", number(rotor));
                let new = match child(&block, "drake:rotor_inertia") {
                    Some((a, b)) => format!("{}{tag}{}", &block[..a], &block[b..]),
                    None => match block.find("</actuator>") {
                        Some(a) => format!("{}  {tag}\n{}", &block[..a], &block[a..]),
                        None => {
                            return Err(format!(
                                "joint `{name}`: its <transmission> has no <actuator>"
                            ))
                        }
                    },
                };
                out.replace_range(start..end, &new);
            }
            None if reflected > 0.0 => {
                added.push_str(&format!(
                    "  <transmission name=\"{name}_rotor\">\n    <type>transmission_interface/SimpleTransmission</type>\n    <joint name=\"{name}\"/>\n    <actuator name=\"{name}_motor\">\n      <drake:rotor_inertia value=\"{}\"/>\n      <drake:gear_ratio value=\"1.0\"/>\n    </actuator>\n  </transmission>\n",
                    number(reflected)
                ));
            }
            _ => {}
        }
    }
    if !added.is_empty() {
        let close = out
            .rfind("</robot>")
            .ok_or("no </robot> to close the file")?;
        out.insert_str(close, &added);
    }
    if out.contains("drake:") && !out.contains("xmlns:drake") {
        let at = out.find("<robot").ok_or("no <robot>")? + "<robot".len();
        out.insert_str(at, " xmlns:drake=\"http://drake.mit.edu\"");
    }
    if !crate::xml::identified(&out) {
        let open = out.find("<robot").ok_or("no <robot>")?;
        let at = open + out[open..].find('>').ok_or("no end to <robot>")? + 1;
        out.insert_str(at, &format!("\n  {}", crate::IDENTIFIED_MARK));
    }
    Ok(out)
}

/// The `<transmission>` of `joint`: the one whose only `<joint>` it names (a ROS
/// `SimpleTransmission` with its `<hardwareInterface>` and `<mechanicalReduction>`, or a Drake
/// one). A transmission of several joints (a differential) is not one joint's.
fn transmission_of(text: &str, joint: &str) -> Option<(usize, usize)> {
    let mut from = 0;
    while let Some(at) = text[from..].find("<transmission") {
        let start = from + at;
        let end = start + text[start..].find("</transmission>")? + "</transmission>".len();
        let block = &text[start..end];
        from = end;
        let joints = block
            .match_indices("<joint")
            .filter(|(i, _)| {
                block[i + "<joint".len()..].starts_with(|c: char| c.is_whitespace() || c == '>')
            })
            .count();
        if joints == 1 && element(block, "joint", joint).is_some() {
            return Some((start, end));
        }
    }
    None
}

/// The `value` attribute of the first `<tag .../>` in `block`.
fn value_in(block: &str, tag: &str) -> Option<f64> {
    let (a, b) = child(block, tag)?;
    let t = &block[a..b];
    let v = t.split("value=").nth(1)?;
    let q = v.chars().next()?;
    v[1..].split(q).next()?.trim().parse().ok()
}
