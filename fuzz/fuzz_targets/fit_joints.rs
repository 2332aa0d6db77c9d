//! What `HandFlow.fitJoints` does with any per-frame joints document: parse, fit the LPF flow,
//! sample and mesh it, write it and read it back. Never panics; a fitted flow always round-trips.
#![no_main]

use fourier_hand_flow::{FitOptions, HandFlow, HandTemplate, JointSequence};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(seq) = JointSequence::from_json(text) else { return };
    if seq.frames.len() > 2_000 {
        return; // keeps one execution short; long clips are the same code path
    }
    // stride/harmonics from the input's length, so the fuzzer reaches other layouts too
    let opts = FitOptions { stride: 1 + data.len() % 4, harmonics: 1 + data.len() % 8, ..FitOptions::default() };
    let Ok(flow) = HandFlow::fit_lpf(&seq, &opts) else { return };
    let out = flow.to_json();
    let back = HandFlow::from_json(&out).unwrap_or_else(|e| panic!("a fitted flow does not parse back: {e}\n{}", out.chars().take(2000).collect::<String>()));
    assert_eq!(back.to_json(), out, "fitted flow round trip");
    let (a, b) = (flow.start_time(), flow.end_time());
    for t in [a, b, 0.5 * (a + b), b + 0.2] {
        for hand in flow.sample(t) {
            let tmpl = HandTemplate::builtin_ref(hand.observation.handedness);
            let mut p = vec![0.0; 3 * tmpl.vertex_count()];
            let _ = flow.mesh(tmpl, &hand, &mut p, None);
        }
    }
});
