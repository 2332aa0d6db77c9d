//! HandFlow documents, JSON (`HandFlow::from_json`, `HandFlow.fromJson` in JS) and the binary form
//! (`HandFlow::from_bytes`, data starting with its magic `FHFB`): never panics; a parsed flow
//! round-trips through both forms (parse → write → parse gives the same flow) and can be sampled
//! and meshed anywhere without panicking (errors are fine: degenerate joints admit no bone frame).
#![no_main]

use fourier_hand_flow::{HandFlow, HandTemplate};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let flow = if data.starts_with(b"FHFB") {
        let Ok(flow) = HandFlow::from_bytes(data) else { return };
        flow
    } else {
        let Ok(text) = std::str::from_utf8(data) else { return };
        let Ok(flow) = HandFlow::from_json(text) else { return };
        flow
    };
    let out = flow.to_json();
    let back = HandFlow::from_json(&out).unwrap_or_else(|e| panic!("written flow does not parse back: {e}\n{}", out.chars().take(2000).collect::<String>()));
    assert_eq!(back, flow, "HandFlow JSON round trip");
    let bytes = HandFlow::from_bytes(&flow.to_bytes()).unwrap_or_else(|e| panic!("a flow's bytes do not read back: {e}"));
    assert_eq!(bytes, flow, "HandFlow binary round trip");
    let (a, b) = (flow.start_time(), flow.end_time());
    let times = [a, b, 0.5 * (a + b), a - 0.1, b + 0.1, 0.0, f64::NAN, f64::INFINITY, -1e300];
    for t in times {
        for hand in flow.sample(t) {
            let tmpl = HandTemplate::builtin_ref(hand.observation.handedness);
            let mut p = vec![0.0; 3 * tmpl.vertex_count()];
            let mut n = vec![0.0; 3 * tmpl.vertex_count()];
            let _ = flow.mesh(tmpl, &hand, &mut p, Some(&mut n));
            let _ = flow.bones(&hand);
        }
    }
});
