//! Messages for a screen: what an error or a warning echoes from its input (a header, a file
//! name, a field) is shown, never obeyed. Control characters (NUL, terminal escapes, carriage
//! returns) are spelled as escapes, a line break becomes a space (a message is one line), and a
//! message is cut to [`MAX_MESSAGE`] characters with how much more there was.

/// The longest message shown, in characters (some forty lines of a terminal).
pub const MAX_MESSAGE: usize = 3000;

/// `text` made safe to print and cut to [`MAX_MESSAGE`] characters.
///
/// ```
/// use usde_sim::words::for_people;
/// assert_eq!(for_people("bad \u{1b}[31mred\0 column\nhere"), "bad \\u{1b}[31mred\\u{0} column here");
/// assert!(for_people(&"x".repeat(100_000)).ends_with("... (97000 more characters)"));
/// ```
pub fn for_people(text: &str) -> String {
    let mut out = String::new();
    for (shown, c) in text.chars().enumerate() {
        if shown == MAX_MESSAGE {
            let more = text.chars().count() - MAX_MESSAGE;
            out.push_str(&format!("... ({more} more characters)"));
            break;
        }
        match c {
            '\n' => out.push(' '),
            c if c.is_control() => out.push_str(&c.escape_unicode().to_string()),
            c => out.push(c),
        }
    }
    out
}
