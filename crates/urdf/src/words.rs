//! Messages for a screen: what an error or a warning echoes from its input (a header, a file
//! name, a field) is shown, never obeyed. Control characters (NUL, terminal escapes, carriage
//! returns) are spelled as escapes, a line break becomes a space (a message is one line), and a
//! message is cut to [`MAX_MESSAGE`] characters with how much more there was.

/// The longest message shown, in characters (some forty lines of a terminal).
pub const MAX_MESSAGE: usize = 3000;

/// `text` made safe to print and cut to [`MAX_MESSAGE`] characters.
///
/// ```
/// use usde_urdf::words::for_people;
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

/// A number for a screen or a table: `digits` significant digits, in scientific notation
/// beyond 1e5 or below 1e-3 (so that 1e308 is `1.00e308`, not 309 digits), `0` for zero.
///
/// ```
/// use usde_urdf::words::number;
/// assert_eq!(number(0.072104, 3), "0.0721");
/// assert_eq!(number(39.23, 3), "39.2");
/// assert_eq!(number(-1.7e308, 3), "-1.70e308");
/// assert_eq!(number(2.5e-6, 3), "2.50e-6");
/// assert_eq!((number(0.0, 3), number(f64::NAN, 3)), ("0".into(), "NaN".into()));
/// ```
pub fn number(v: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if v == 0.0 || !v.is_finite() {
        return format!("{v}").replace("-0", "0");
    }
    let magnitude = v.abs().log10().floor() as i32;
    if !(-3..5).contains(&magnitude) {
        return format!("{v:.*e}", digits - 1);
    }
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    format!("{v:.decimals$}")
}
