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

#[test]
fn the_no_limit_macro_is_the_largest_finite_real() {
    let h =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("include/flexarm_rt.h"))
            .unwrap();
    let value = |prefix: &str| -> String {
        let line = h
            .lines()
            .filter(|l| l.starts_with("#define FLEXARM_RT_NO_LIMIT "))
            .nth(if prefix == "f32" { 0 } else { 1 })
            .unwrap();
        line.split_whitespace().nth(2).unwrap().to_string()
    };
    assert_eq!(
        value("f32").trim_end_matches('f').parse::<f32>().unwrap(),
        f32::MAX
    );
    assert_eq!(value("f64").parse::<f64>().unwrap(), f64::MAX);
    assert_eq!(flexarm_rt_ffi::FLEXARM_RT_NO_LIMIT, f64::MAX);
}
