//! Copies the template asset into OUT_DIR so the crate builds even before the asset exists
//! (the converter that makes it, `fhf convert-template`, lives in this crate).
fn main() {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/template/hand_template.fhft");
    println!("cargo:rerun-if-changed={}", src.display());
    let out = std::path::Path::new(&std::env::var("OUT_DIR").unwrap()).join("hand_template.fhft");
    let bytes = std::fs::read(&src).unwrap_or_default();
    std::fs::write(out, bytes).unwrap();
}
