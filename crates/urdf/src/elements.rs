//! Where a URDF's elements lie in its text, found by an XML parser (quick-xml): each element's
//! tag, its `name` attribute as XML reads it (entities such as `&amp;` resolved, any quoting and
//! any spaces around `=`), and the byte ranges of its opening tag and of the whole element. The
//! writer edits the text at these ranges, so that everything it does not change (comments,
//! layout, other elements) stays byte for byte.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// One element of a document.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Element {
    /// The qualified tag (`link`, `drake:rotor_inertia`).
    pub tag: String,
    /// Its `name` attribute, unescaped.
    pub name: Option<String>,
    /// Its `value` attribute, unescaped.
    pub value: Option<String>,
    /// Where its opening tag starts (`<`) and ends (past `>`).
    pub start: usize,
    pub open_end: usize,
    /// Where its closing tag starts (`open_end` for `<tag/>`), and the element's end (past the
    /// closing `>`).
    pub close: usize,
    pub end: usize,
    /// Whether it is written `<tag .../>`.
    pub empty: bool,
    /// Its depth: 0 for the root.
    pub depth: usize,
    /// Its attributes' keys.
    pub keys: Vec<String>,
}

/// The elements of `text`, in document order; a text that is not well-formed XML is an error.
pub(crate) fn elements(text: &str) -> Result<Vec<Element>, String> {
    let mut reader = Reader::from_str(text);
    let mut out: Vec<Element> = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    loop {
        let before = reader.buffer_position() as usize;
        let event = reader
            .read_event()
            .map_err(|e| format!("not well-formed XML near byte {before}: {e}"))?;
        let after = reader.buffer_position() as usize;
        let (e, empty) = match event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                let i = open.pop().ok_or("a closing tag without its opening one")?;
                out[i].close = before;
                out[i].end = after;
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let mut element = read(&reader, &e, before, after, open.len())?;
        element.empty = empty;
        if !empty {
            open.push(out.len());
        }
        out.push(element);
    }
    if !open.is_empty() {
        return Err("an element is not closed".into());
    }
    Ok(out)
}

fn read(
    reader: &Reader<&[u8]>,
    e: &BytesStart,
    start: usize,
    open_end: usize,
    depth: usize,
) -> Result<Element, String> {
    let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    let (mut name, mut value, mut keys) = (None, None, Vec::new());
    for a in e.attributes() {
        let a = a.map_err(|err| format!("<{tag}> near byte {start}: {err}"))?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let text = || {
            a.decode_and_unescape_value(reader.decoder())
                .map(|v| v.into_owned())
                .map_err(|err| format!("<{tag}> near byte {start}: `{key}`: {err}"))
        };
        match key.as_str() {
            "name" => name = Some(text()?),
            "value" => value = Some(text()?),
            _ => {}
        }
        keys.push(key);
    }
    Ok(Element {
        tag,
        name,
        value,
        start,
        open_end,
        close: open_end,
        end: open_end,
        empty: false,
        depth,
        keys,
    })
}

/// The element `<tag name="name">` right under the root (a `<link>` or `<joint>` of `<robot>`).
pub(crate) fn top(all: &[Element], tag: &str, name: &str) -> Option<Element> {
    all.iter()
        .find(|e| e.depth == 1 && e.tag == tag && e.name.as_deref() == Some(name))
        .cloned()
}

/// The elements inside `parent` (its descendants), in document order.
pub(crate) fn inside<'a>(
    all: &'a [Element],
    parent: &Element,
) -> impl Iterator<Item = &'a Element> {
    let (from, to, depth) = (parent.open_end, parent.close, parent.depth);
    all.iter()
        .filter(move |e| e.depth > depth && e.start >= from && e.end <= to)
}
