//! The README's Rust quick start is `examples/quick_start.rs` as it is (from its first `use`),
//! so that what `.ci/run` runs from the repository root is what a reader copies.

use std::path::Path;

#[test]
fn the_readmes_rust_quick_start_is_the_example() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let example =
        std::fs::read_to_string(root.join("crates/urdf/examples/quick_start.rs")).unwrap();
    let block = readme
        .split("```rust,no_run\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("the README has a ```rust,no_run block");
    let code = &example[example.find("use ").unwrap()..];
    assert_eq!(
        block.trim_end(),
        code.trim_end(),
        "README.md and quick_start.rs differ"
    );
}
