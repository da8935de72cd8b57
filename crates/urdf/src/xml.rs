//! Text-level checks on URDF that the XML parser does not make: the nesting depth (before
//! parsing, so that a hostile file cannot exhaust the parser's stack), the numeric attribute that
//! broke a parse (named with its link or joint and line), and whether a link has an `<inertial>`
//! (the parser fills a missing one with zeros); and the transmissions' rotor inertia (which the
//! parser does not read), the last two on the document as [`crate::elements`] finds it.

use crate::elements::{elements, inside, top, Element};

/// The deepest element nesting a URDF may have (the XML parser recurses per level).
pub const MAX_XML_DEPTH: usize = 64;

/// The line where the element nesting of `xml` first exceeds `limit`, if it does. A scan of the
/// tags only (comments, CDATA, declarations and processing instructions skipped), so that the
/// parser is never handed a file that would exhaust its stack.
pub(crate) fn too_deep(xml: &str, limit: usize) -> Option<usize> {
    let b = xml.as_bytes();
    let (mut i, mut depth, mut line) = (0, 0usize, 1);
    let skip_to = |from: usize, end: &str| {
        xml[from..]
            .find(end)
            .map_or(b.len(), |k| from + k + end.len())
    };
    while i < b.len() {
        match b[i] {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b'<' if xml[i..].starts_with("<!--") => i = skip_to(i, "-->"),
            b'<' if xml[i..].starts_with("<![CDATA[") => i = skip_to(i, "]]>"),
            b'<' if b.get(i + 1).is_some_and(|c| *c == b'?' || *c == b'!') => i = skip_to(i, ">"),
            b'<' if b.get(i + 1) == Some(&b'/') => {
                depth = depth.saturating_sub(1);
                i = skip_to(i, ">");
            }
            b'<' => {
                let end = skip_to(i, ">");
                if !xml[i..end].ends_with("/>") {
                    depth += 1;
                    if depth > limit {
                        return Some(line);
                    }
                }
                line += xml[i..end].matches('\n').count();
                i = end;
            }
            _ => i += 1,
        }
    }
    None
}

/// The attributes of URDF elements that hold numbers.
const NUMERIC: [(&str, &[&str]); 6] = [
    ("mass", &["value"]),
    ("inertia", &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]),
    ("origin", &["xyz", "rpy"]),
    ("axis", &["xyz"]),
    ("limit", &["lower", "upper", "effort", "velocity"]),
    ("dynamics", &["damping", "friction"]),
];

/// On a parse failure, the first numeric attribute that is not a number, named with its link or
/// joint, element, attribute and line (the parser's own message names none of them).
pub(crate) fn bad_number(xml: &str) -> Option<String> {
    let mut owners: Vec<(String, usize)> = Vec::new(); // ("link `x`", depth)
    let mut depth = 0usize;
    let mut rest = xml;
    let mut offset = 0;
    while let Some(start) = rest.find('<') {
        let tag_end = rest[start..].find('>')? + start;
        let tag = &rest[start + 1..tag_end];
        let line = xml[..offset + start].matches('\n').count() + 1;
        if tag.starts_with('/') {
            depth = depth.saturating_sub(1);
            while owners.last().is_some_and(|o| o.1 > depth) {
                owners.pop();
            }
        } else if !tag.starts_with('!') && !tag.starts_with('?') {
            let closed = tag.ends_with('/');
            let body = tag.trim_end_matches('/');
            let name = body.split_whitespace().next().unwrap_or("");
            let attrs = attributes(body);
            if !closed {
                depth += 1;
            }
            if name == "link" || name == "joint" {
                let n = attrs
                    .iter()
                    .find(|(k, _)| *k == "name")
                    .map_or("?", |a| a.1);
                owners.push((format!("{name} `{}`", one_line(n)), depth));
            }
            if let Some((_, numeric)) = NUMERIC.iter().find(|(e, _)| *e == name) {
                for (k, v) in &attrs {
                    if numeric.contains(k)
                        && v.split_whitespace().any(|x| x.parse::<f64>().is_err())
                    {
                        let owner = owners.last().map_or("robot", |o| o.0.as_str());
                        return Some(format!(
                            "{owner}: <{name} {k}=\"{}\">: `{k}` is not a number (line {line})",
                            one_line(v)
                        ));
                    }
                }
            }
        }
        offset += tag_end + 1;
        rest = &rest[tag_end + 1..];
    }
    None
}

/// `key="value"` (or single-quoted) pairs of a start tag's text.
fn attributes(tag: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    let mut rest = tag;
    while let Some(eq) = rest.find('=') {
        let key = rest[..eq].split_whitespace().last().unwrap_or("");
        let after = rest[eq + 1..].trim_start();
        let Some(quote) = after.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            break;
        };
        let Some(close) = after[1..].find(quote) else {
            break;
        };
        out.push((key, &after[1..1 + close]));
        rest = &after[close + 2..];
    }
    out
}

/// Whether the `<link name="...">` element of `link` has an `<inertial>` child (urdf-rs fills a
/// missing one with zeros, so the document is asked).
pub(crate) fn has_inertial(all: &[Element], link: &str) -> bool {
    top(all, "link", link)
        .is_some_and(|l| inside(all, &l).any(|e| e.depth == l.depth + 1 && e.tag == "inertial"))
}

/// The rotor inertia reflected to each joint that a Drake-style `<transmission>` gives:
/// `<joint name="J"/>` with `<actuator>` holding `<drake:rotor_inertia value="I"/>` and
/// optionally `<drake:gear_ratio value="G"/>`, reflected as `I G^2` (Drake's convention). Returns
/// `(joint, I G^2)` pairs, or an error naming a value that is not a non-negative number.
pub(crate) fn rotor_inertias(xml: &str) -> Result<Vec<(String, f64)>, String> {
    let all = elements(xml)?;
    let mut out = Vec::new();
    for t in all
        .iter()
        .filter(|e| e.depth == 1 && e.tag == "transmission")
    {
        let within: Vec<&Element> = inside(&all, t).collect();
        let value = |tag: &str| -> Result<Option<f64>, String> {
            let Some(e) = within.iter().find(|e| e.tag == tag) else {
                return Ok(None);
            };
            let v = e.value.as_deref().unwrap_or("");
            match v.trim().parse::<f64>() {
                Ok(x) if x.is_finite() && x >= 0.0 => Ok(Some(x)),
                _ => Err(format!(
                    "<{tag} value=\"{}\">: must be a non-negative number",
                    one_line(v)
                )),
            }
        };
        let Some(inertia) = value("drake:rotor_inertia")? else {
            continue;
        };
        let ratio = value("drake:gear_ratio")?.unwrap_or(1.0);
        if let Some(name) = within
            .iter()
            .find(|e| e.tag == "joint")
            .and_then(|e| e.name.clone())
        {
            out.push((name, inertia * ratio * ratio));
        }
    }
    Ok(out)
}

/// Whether `text` carries [`crate::IDENTIFIED_MARK`] in a comment (a file `usde identify` wrote).
pub(crate) fn identified(text: &str) -> bool {
    text.contains(crate::IDENTIFIED_MARK)
}

/// A value from the file as a message quotes it: on one line (a newline or a quote escaped, as
/// Rust writes a string) and at most 60 characters, so that the error stays the one line a
/// front end prints.
fn one_line(v: &str) -> String {
    let escaped: String = v.escape_debug().collect();
    match escaped.char_indices().nth(60) {
        Some((at, _)) => format!("{}...", &escaped[..at]),
        None => escaped,
    }
}
