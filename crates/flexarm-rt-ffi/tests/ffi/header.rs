//! `include/flexarm_rt.h` is what cbindgen 0.29 generates from `src/lib.rs` with `cbindgen.toml`:
//! regenerated in memory and compared, so a stale header fails `cargo test --workspace` (and so
//! CI). `FLEXARM_BLESS=1 cargo test -p flexarm-rt-ffi --test ffi header` rewrites it.

use std::path::Path;

#[test]
fn committed_header_is_what_cbindgen_generates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen cannot generate the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let path = dir.join("include/flexarm_rt.h");
    if std::env::var_os("FLEXARM_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("cannot write the header");
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{} is stale: regenerate it with `FLEXARM_BLESS=1 cargo test -p flexarm-rt-ffi --test ffi header` and commit it",
        path.display()
    );
}
