//! Points the crate at the template asset, so the crate builds even before the asset exists
//! (the converter that makes it, `fhf convert-template`, lives in this crate): when
//! `models/template/hand_template.fhft` is missing an empty stand-in is embedded and
//! `HandTemplate::builtin_right` says to run `models/template/convert.sh`.
//!
//! The manifest directory is read when the script runs, not when it is compiled: cargo gives a
//! workspace member the same unit hash in every checkout, so two checkouts sharing one target
//! directory share this script's binary, and a path compiled in would point at the other checkout.
fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR for build scripts");
    let src = std::path::Path::new(&manifest).join("../models/template/hand_template.fhft");
    println!("cargo:rerun-if-changed={}", src.display());
    let path = if src.exists() {
        src.canonicalize().expect("asset path resolves")
    } else {
        let stand_in = std::path::Path::new(&std::env::var("OUT_DIR").unwrap()).join("missing_template.fhft");
        std::fs::write(&stand_in, b"").unwrap();
        stand_in
    };
    println!("cargo:rustc-env=FHF_TEMPLATE_PATH={}", path.display());
}
