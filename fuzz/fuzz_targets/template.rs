//! The template asset (`HandTemplate::from_bytes`, the `FHFT` binary): never panics; a parsed
//! template writes bytes that parse back to the same template, and mirroring is an involution.
#![no_main]

use fourier_hand_flow::HandTemplate;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(t) = HandTemplate::from_bytes(data) else { return };
    let bytes = t.to_bytes().expect("a parsed template is a right hand");
    let back = HandTemplate::from_bytes(&bytes).unwrap_or_else(|e| panic!("written template does not parse back: {e}"));
    assert!(back == t, "template round trip");
    assert!(t.mirrored().mirrored() == t, "mirror twice");
    assert!(t.mirrored().to_bytes().is_err(), "a left template is not written");
});
