//! The type stubs list the kinds the core has: the `Kind = Literal[...]` line of
//! `python/usde/__init__.pyi` is generated from `usde_core::compose::Kind::ALL`.
//! `USDE_BLESS=1 cargo test -p usde-python --test stubs` rewrites it.

use usde_core::compose::Kind;

#[test]
fn the_stubs_list_every_kind() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../python/usde/__init__.pyi"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let names: Vec<String> = Kind::ALL
        .iter()
        .map(|k| format!("\"{}\"", k.name()))
        .collect();
    let line = format!("Kind = Literal[{}]", names.join(", "));
    let current = text.lines().find(|l| l.starts_with("Kind = Literal["));
    if std::env::var_os("USDE_BLESS").is_some() {
        let old = current
            .expect("the stubs have a `Kind = Literal[...]` line")
            .to_string();
        std::fs::write(path, text.replace(&old, &line)).unwrap();
        return;
    }
    assert_eq!(
        current,
        Some(line.as_str()),
        "python/usde/__init__.pyi is stale: run USDE_BLESS=1 cargo test -p usde-python --test stubs"
    );
}
