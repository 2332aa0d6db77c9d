//! Per-frame joints JSON (`JointSequence::from_json`, what `HandFlow.fitJoints` and `fhf fit`
//! read): never panics; whatever parses writes a document that parses back to the same sequence.
#![no_main]

use fourier_hand_flow::JointSequence;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(seq) = JointSequence::from_json(text) else { return };
    let out = seq.to_json();
    let back = JointSequence::from_json(&out).unwrap_or_else(|e| panic!("written joints do not parse back: {e}\n{}", out.chars().take(2000).collect::<String>()));
    assert_eq!(back, seq, "joints JSON round trip");
    assert_eq!(back.to_json(), out, "writing is deterministic");
});
