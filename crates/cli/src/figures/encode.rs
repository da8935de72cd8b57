//! How a page carries numbers and data: short decimals, and gzip in base64. Shared by the
//! page ([`super::html`]) and its 3-D view ([`super::view3d`]), which depend on it and not on
//! each other's helpers.

/// `bytes` gzip-compressed, in base64: how a page carries its data (the page's `gunzip`
/// inflates it).
pub(crate) fn gzip_base64(bytes: &[u8]) -> String {
    use base64::Engine as _;
    use std::io::Write as _;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    // Writing into a Vec cannot fail.
    let _ = gz.write_all(bytes);
    let packed = gz.finish().unwrap_or_default();
    base64::engine::general_purpose::STANDARD.encode(packed)
}

/// `x` to 6 significant digits, in its shortest form (a screen and a cursor readout need no
/// more; the CSVs have every digit).
pub(crate) fn short(x: f64) -> String {
    let s = format!("{x:.5e}");
    let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
    let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
    let exponent: i32 = exponent.parse().unwrap_or(0);
    if exponent == 0 {
        mantissa.to_string()
    } else if (-4..0).contains(&exponent) || (1..6).contains(&exponent) {
        // Plain decimals where they are not longer.
        let v: f64 = format!("{mantissa}e{exponent}").parse().unwrap_or(x);
        let plain = format!("{v}");
        let sci = format!("{mantissa}e{exponent}");
        if plain.len() <= sci.len() {
            plain
        } else {
            sci
        }
    } else {
        format!("{mantissa}e{exponent}")
    }
}
