//! The committed header `crates/ffi/include/usde.h` is what cbindgen makes of the current
//! source. `USDE_BLESS=1 cargo test -p usde-ffi --test header` rewrites it.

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
    let path = format!("{dir}/include/usde.h");
    if std::env::var_os("USDE_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "crates/ffi/include/usde.h is stale: run USDE_BLESS=1 cargo test -p usde-ffi --test header"
    );
}
