//! The committed header `crates/ffi/include/usde.h` is what cbindgen makes of the current
//! source, made C89 (`/* */` comments after `#endif`, no comma after an enumeration's last
//! value: `.ci/run` compiles it with `-std=c89 -pedantic -Werror`).
//! `USDE_BLESS=1 cargo test -p usde-ffi --test header` rewrites it.

/// cbindgen's output as C89: its `// ...` after `#endif` and `}` become `/* ... */`, and the
/// comma after an enumeration's last value goes.
fn c89(header: &str) -> String {
    let lines: Vec<&str> = header.lines().collect();
    let mut out = String::new();
    for (i, line) in lines.iter().enumerate() {
        let mut line = line.to_string();
        if let Some(at) = line.find("//") {
            let (code, comment) = line.split_at(at);
            line = format!("{code}/* {} */", comment.trim_start_matches('/').trim());
        }
        let closes = lines.get(i + 1).is_some_and(|next| next.starts_with('}'));
        if closes && line.ends_with(',') {
            line.pop();
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

#[test]
fn the_committed_header_is_current() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let config = cbindgen::Config::from_file(format!("{dir}/cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen could not read crates/ffi/src")
        .write(&mut generated);
    let generated = c89(&String::from_utf8(generated).unwrap()).into_bytes();
    let path = format!("{dir}/include/usde.h");
    if std::env::var_os("USDE_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "crates/ffi/include/usde.h is stale: run USDE_BLESS=1 cargo test -p usde-ffi --test header"
    );
    // A C reader sees no rustdoc link syntax: the doc comments of exported items name things
    // in plain backquotes.
    let text = String::from_utf8_lossy(&generated);
    let links: Vec<&str> = text.lines().filter(|l| l.contains("[`")).collect();
    assert!(links.is_empty(), "rustdoc links in the header: {links:#?}");
}
