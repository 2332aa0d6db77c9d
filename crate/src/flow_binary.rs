//! The binary form of a HandFlow: the JSON document ([`crate::flow_json`]) without its
//! coefficients as a header, and the coefficients as raw little-endian f32 after it.
//!
//! What a worker posts to the page: a live `full` stream's shaped fit (package/shaper.js) is
//! 1.5 MB of JSON a hand, 22 ms to parse in wasm, on the thread that draws; the binary form is
//! about half the bytes and is read with a copy. Also a compact file.
//!
//! Layout: the magic `FHFB`; a u32 (little-endian) version, 1; a u32 header length h; h bytes of
//! header JSON, `{"flow": <the HandFlow document, every "joints" and "vertices" empty>, "points":
//! [one number per window, document order: its shape flow's points, 0 for none]}`; zero bytes to
//! a multiple of 4; then for every window in document order its joints' 21 × 3 × (2N+1)
//! coefficients and, when its `points` > 0, its vertices' `points` × 3 × (2N+1), as f32 LE.
//! Read back through the JSON document's own validation (every limit of [`crate::flow_json`]), so
//! a flow reads back bit for bit, and a damaged one is an [`Error::InvalidInput`] or
//! [`Error::Json`] naming what is wrong.

use crate::error::{Error, Result};
use crate::flow::HandFlow;
use crate::flow_json::{Doc, MAX_POINTS};
use crate::fourier::{Basis, MAX_HARMONICS};
use crate::skeleton::NUM_JOINTS;
use serde::{Deserialize, Serialize};

const MAGIC: &[u8; 4] = b"FHFB";
/// Version of the binary form written by this build.
pub const BINARY_VERSION: u32 = 1;
/// Bytes before the header: magic, version, header length.
const PREFIX: usize = 12;

#[derive(Serialize, Deserialize)]
struct Header {
    flow: Doc,
    points: Vec<usize>,
}

fn input(message: String) -> Error {
    Error::input("binary HandFlow", message)
}

impl HandFlow {
    /// The binary form (module documentation).
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let windows = || self.tracks.iter().flat_map(|t| &t.segments).flat_map(|s| &s.windows);
        let points = windows().map(|w| w.vertices.as_ref().map_or(0, |v| v.points())).collect();
        let header = serde_json::to_vec(&Header { flow: self.doc(false), points }).expect("plain data serialises");
        let floats: usize = windows().map(|w| w.joints.coeffs().len() + w.vertices.as_ref().map_or(0, |v| v.coeffs().len())).sum();
        let mut out = Vec::with_capacity(PREFIX + header.len() + 3 + 4 * floats);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&BINARY_VERSION.to_le_bytes());
        out.extend_from_slice(&u32::try_from(header.len()).expect("a header of at most 2³² bytes").to_le_bytes());
        out.extend_from_slice(&header);
        out.resize(out.len().next_multiple_of(4), 0);
        for w in windows() {
            for x in w.joints.coeffs().iter().chain(w.vertices.iter().flat_map(|v| v.coeffs())) {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out
    }

    /// Reads the binary form and validates it as [`HandFlow::from_json`] does.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        if bytes.len() < PREFIX || &bytes[..4] != MAGIC {
            return Err(input(format!("does not start with the magic \"FHFB\" and its 8-byte prefix ({} bytes)", bytes.len())));
        }
        let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
        let version = word(4);
        if version != BINARY_VERSION {
            return Err(Error::UnsupportedVersion { found: version, supported: BINARY_VERSION });
        }
        let end = PREFIX.saturating_add(word(8) as usize);
        if end > bytes.len() {
            return Err(input(format!("the header needs {end} bytes, the data has {}", bytes.len())));
        }
        let mut header: Header = serde_json::from_slice(&bytes[PREFIX..end]).map_err(|source| Error::Json { what: "binary HandFlow header", source })?;
        let harmonics = header.flow.harmonics;
        if harmonics == 0 || harmonics > MAX_HARMONICS {
            return Err(Error::input("harmonics", format!("must be 1..={MAX_HARMONICS}")));
        }
        let per = Basis::new(harmonics).per_point();
        let mut windows: Vec<_> = header.flow.tracks.iter_mut().flat_map(|t| &mut t.segments).flat_map(|s| &mut s.windows).collect();
        if header.points.len() != windows.len() {
            return Err(input(format!("{} point counts for {} windows", header.points.len(), windows.len())));
        }
        if let Some(p) = header.points.iter().find(|&&p| p > MAX_POINTS) {
            return Err(input(format!("a window's shape flow of {p} points, more than {MAX_POINTS}")));
        }
        // at most 2²² windows of 2²⁰ + 21 points each: the sum fits a u64, and a usize on wasm32 is checked
        let needed: u64 = header.points.iter().map(|&p| ((p + NUM_JOINTS) * per) as u64).sum();
        let payload = &bytes[end.next_multiple_of(4).min(bytes.len())..];
        if payload.len() as u64 != 4 * needed {
            return Err(input(format!("{} bytes of coefficients after the header, its windows need {}", payload.len(), 4 * needed)));
        }
        let mut floats = payload.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")));
        for (w, &points) in windows.iter_mut().zip(&header.points) {
            w.joints = floats.by_ref().take(NUM_JOINTS * per).collect();
            w.vertices = (points > 0).then(|| floats.by_ref().take(points * per).collect());
        }
        Self::from_doc(header.flow)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::{FitOptions, HandFlow};
    use crate::fourier::FourierFlow;
    use crate::shape_flow::{ShapeInputs, WindowShaper};
    use crate::synth::{synthesize, SynthOptions};
    use crate::testing::KeepLpf;

    /// A displacement of its own for every vertex and coefficient (any bit pattern round-trips).
    struct Ramp;
    impl WindowShaper for Ramp {
        fn shape(&self, inputs: &ShapeInputs) -> Result<FourierFlow> {
            let b = Basis::default();
            let coeffs = (0..inputs.vertices * b.per_point()).map(|i| (i as f32 * 0.618).sin() * 1e-3).collect();
            FourierFlow::from_coeffs(b, coeffs)
        }
    }

    fn full() -> HandFlow {
        let seq = synthesize(&SynthOptions { seconds: 3.0, fps: 30.0, seed: 2, two_hands: true, noise: true, ..SynthOptions::default() }).observed;
        HandFlow::fit_full(&seq, &FitOptions::default(), Some(&KeepLpf), Some(&Ramp)).unwrap()
    }

    crate::core_test!(a_flow_reads_back_from_its_bytes_bit_for_bit, {
        let flow = full();
        assert!(flow.tracks.iter().flat_map(|t| &t.segments).flat_map(|s| &s.windows).any(|w| w.vertices.is_some()));
        let bytes = flow.to_bytes();
        assert_eq!(HandFlow::from_bytes(&bytes).unwrap(), flow);
        assert!(2 * bytes.len() < flow.to_json().len(), "{} bytes against {} of JSON", bytes.len(), flow.to_json().len());
        // without shape flow too, and the same flow as its JSON gives
        let seq = synthesize(&SynthOptions { seconds: 2.0, fps: 30.0, seed: 4, ..SynthOptions::default() }).observed;
        let lpf = HandFlow::fit_lpf(&seq, &FitOptions::default()).unwrap();
        assert_eq!(HandFlow::from_bytes(&lpf.to_bytes()).unwrap(), HandFlow::from_json(&lpf.to_json()).unwrap());
    });

    crate::core_test!(damaged_bytes_are_refused_with_what_is_wrong, {
        let flow = full();
        let bytes = flow.to_bytes();
        let err = |b: &[u8]| HandFlow::from_bytes(b).unwrap_err().to_string();
        assert!(err(b"").contains("magic"));
        assert!(err(b"{\"format\": \"fourier-hand-flow\"}").contains("magic"));
        let mut v2 = bytes.clone();
        v2[4] = 2;
        assert!(matches!(HandFlow::from_bytes(&v2), Err(Error::UnsupportedVersion { found: 2, .. })));
        // cut anywhere: in the prefix, the header, the padding, the coefficients
        let h = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
        for cut in [5, 11, 12, 12 + h / 2, 12 + h, bytes.len() - 4, bytes.len() - 1] {
            assert!(HandFlow::from_bytes(&bytes[..cut]).is_err(), "cut at {cut} of {}", bytes.len());
        }
        let mut longer = bytes.clone();
        longer.extend_from_slice(&[0; 4]);
        assert!(err(&longer).contains("coefficients after the header"));
        // a coefficient made NaN is refused as the JSON's would be, with its place
        let mut nan = bytes.clone();
        let at = nan.len() - 4;
        nan[at..].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(err(&nan).contains("vertices coefficient"), "{}", err(&nan));
        // the header's point counts must match its windows
        let mut header: serde_json::Value = serde_json::from_slice(&bytes[12..12 + h]).unwrap();
        header["points"].as_array_mut().unwrap().pop();
        let text = serde_json::to_vec(&header).unwrap();
        let mut b = b"FHFB".to_vec();
        b.extend_from_slice(&1u32.to_le_bytes());
        b.extend_from_slice(&(text.len() as u32).to_le_bytes());
        b.extend_from_slice(&text);
        assert!(err(&b).contains("point counts"));
    });
}
