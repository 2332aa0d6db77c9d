//! The wasm-bindgen API: a thin layer over the core and the WebGL2 renderer.
//!
//! JS names are camelCase. Every fallible call returns `Result<_, JsError>`, so a bad input is a
//! JS `Error` with the core's message; nothing here panics on input (the panic hook only helps
//! diagnose bugs).
//!
//! ```js
//! import init, { HandFlow, Renderer } from './pkg/fourier_hand_flow.js';
//! await init();
//! const flow = HandFlow.fitJoints(await (await fetch('sample/joints.json')).text());
//! const renderer = new Renderer(canvas);
//! renderer.setFlow(flow);
//! renderer.draw(0.5);
//! ```

pub mod gl;
mod xr;

use crate::flow::{FitOptions, HandFlow};
use crate::joints_json::{frame_json, JointSequence};
use crate::template::{HandTemplate, Handedness};
use js_sys::Float32Array;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(start)]
fn start() {
    run_static_constructors();
    console_error_panic_hook::set_once();
}

/// The static constructors (tract registers its ops and transforms from them), once, at start
/// (the glue calls `start` right after instantiating, in every init path). Calling them here is
/// also what keeps wasm-ld from wrapping *every* export in a call to them, which it does when
/// nothing in the inputs calls them: measured 3 µs per JS → wasm call in the SIMD build (30–80
/// ns in the core build, which has none), the registrations re-run on each call.
fn run_static_constructors() {
    extern "C" {
        fn __wasm_call_ctors();
    }
    // SAFETY: the linker's synthetic function that runs the module's constructors; called once,
    // before anything else runs in the instance (wasm-bindgen's start)
    unsafe { __wasm_call_ctors() }
}

/// A stream's averages (`streamStride`'s `memory`) in, the newest frame scored into them when
/// `score`, the stride they choose returned and the averages written back.
fn stream_choice(seq: &JointSequence, memory: &mut [f64], score: bool) -> Result<usize, JsError> {
    let mut m = crate::window_choice::ForwardMemory::default();
    if memory.len() != m.scores.len() {
        return Err(JsError::new(&format!("invalid argument: memory must hold {} numbers, got {}", m.scores.len(), memory.len())));
    }
    m.scores.copy_from_slice(memory);
    let opts = FitOptions::default();
    let stride = if score { m.choose(seq, &opts).map_err(js)? } else { m.stride(&opts) };
    memory.copy_from_slice(&m.scores);
    Ok(stride)
}

/// A stream's refit from one parse: the forward choice ([`stream_choice`]), then the fit at it.
fn stream_fit(
    joints_json: &str,
    memory: &mut [f64],
    score: bool,
    refiner: Option<&dyn crate::joint_flow::WindowRefiner>,
    shaper: Option<&dyn crate::shape_flow::WindowShaper>,
    refine_from: Option<f64>,
) -> Result<JsHandFlow, JsError> {
    let seq = JointSequence::from_json(joints_json).map_err(js)?;
    let stride = stream_choice(&seq, memory, score)?;
    let opts = FitOptions { auto_stride: true, refine_from: refine_from.unwrap_or(f64::NEG_INFINITY), ..FitOptions::default() };
    Ok(JsHandFlow { inner: HandFlow::fit_with_lpf_stride(&seq, &opts, stride, refiner, shaper).map_err(js)? })
}

fn js(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// Seconds a full-length learned window spans at `fps` (`window_choice::learned_window_seconds`,
/// 17 samples): what a learned or full stream keeps at least, so that its networks refine.
#[wasm_bindgen(js_name = learnedWindowSeconds)]
#[must_use]
pub fn learned_window_seconds(fps: f64) -> f64 {
    crate::window_choice::learned_window_seconds(fps, FitOptions::default().window)
}

/// Number of vertices of the canonical template.
#[wasm_bindgen(js_name = templateVertexCount)]
#[must_use]
pub fn template_vertex_count() -> usize {
    HandTemplate::builtin_ref(Handedness::Right).vertex_count()
}

/// Triangles of the template (`3 × F` vertex indices) for a hand side ("left" or "right").
#[wasm_bindgen(js_name = templateTriangles)]
pub fn template_triangles(side: &str) -> Result<Vec<u32>, JsError> {
    let side = parse_side(side)?;
    Ok(HandTemplate::builtin_ref(side).triangles().iter().flatten().copied().collect())
}

/// Texture coordinates of the template (`2 × V` floats).
#[wasm_bindgen(js_name = templateUvs)]
#[must_use]
pub fn template_uvs() -> Vec<f32> {
    HandTemplate::builtin_ref(Handedness::Right).uvs().iter().flatten().copied().collect()
}

/// Canonical (rest) vertex positions of the template for a hand side (`3 × V` floats, metres):
/// what `boneMatrices` transforms (the bind pose is the identity).
#[wasm_bindgen(js_name = templatePositions)]
pub fn template_positions(side: &str) -> Result<Vec<f32>, JsError> {
    Ok(HandTemplate::builtin_ref(parse_side(side)?).positions().iter().flatten().copied().collect())
}

/// Canonical unit vertex normals of the template for a hand side (`3 × V` floats).
#[wasm_bindgen(js_name = templateNormals)]
pub fn template_normals(side: &str) -> Result<Vec<f32>, JsError> {
    Ok(HandTemplate::builtin_ref(parse_side(side)?).normals().iter().flatten().copied().collect())
}

/// Skinning bone indices (`4 × V`, bones 0..20) of the template; the same for both sides.
#[wasm_bindgen(js_name = templateSkinIndices)]
#[must_use]
pub fn template_skin_indices() -> Vec<u8> {
    HandTemplate::builtin_ref(Handedness::Right).bone_indices().iter().flatten().copied().collect()
}

/// Skinning weights (`4 × V`, each vertex's four sum to 1) of the template; the same for both sides.
#[wasm_bindgen(js_name = templateSkinWeights)]
#[must_use]
pub fn template_skin_weights() -> Vec<f32> {
    HandTemplate::builtin_ref(Handedness::Right).bone_weights().iter().flatten().copied().collect()
}

fn parse_side(side: &str) -> Result<Handedness, JsError> {
    match side {
        "left" => Ok(Handedness::Left),
        "right" => Ok(Handedness::Right),
        other => Err(JsError::new(&format!("hand side must be \"left\" or \"right\", got {other:?}"))),
    }
}

/// A hand template asset (`FHFT` bytes, e.g. `models/template/hand_template.fhft`), parsed and
/// validated as the built-in one is; throws on truncated or corrupt bytes.
#[wasm_bindgen(js_name = HandTemplate)]
pub struct JsHandTemplate {
    inner: HandTemplate,
}

#[wasm_bindgen(js_class = HandTemplate)]
impl JsHandTemplate {
    /// Parses template bytes (a right hand).
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8]) -> Result<JsHandTemplate, JsError> {
        Ok(JsHandTemplate { inner: HandTemplate::from_bytes(bytes).map_err(js)? })
    }

    /// The template built into the package, for "left" or "right".
    pub fn builtin(side: &str) -> Result<JsHandTemplate, JsError> {
        Ok(JsHandTemplate { inner: HandTemplate::builtin(parse_side(side)?) })
    }

    /// Number of vertices.
    #[wasm_bindgen(getter, js_name = vertexCount)]
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.inner.vertex_count()
    }

    /// Number of triangles.
    #[wasm_bindgen(getter, js_name = triangleCount)]
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.inner.triangles().len()
    }

    /// "left" or "right".
    #[wasm_bindgen(getter)]
    #[must_use]
    pub fn side(&self) -> String {
        self.inner.side().as_str().to_string()
    }

    /// The asset bytes again (right hands only: the asset stores a right hand).
    #[wasm_bindgen(js_name = toBytes)]
    pub fn to_bytes(&self) -> Result<Vec<u8>, JsError> {
        self.inner.to_bytes().map_err(js)
    }
}

/// Refuses ONNX bytes whose model does not have `want` inputs before a network sets its input
/// facts (tract indexes inputs unchecked there: another model would be a wasm abort).
#[cfg(feature = "tract")]
fn check_inputs(what: &'static str, onnx: &[u8], want: usize) -> Result<(), JsError> {
    let (inputs, _) = crate::psi::models::onnx_io_counts(what, onnx).map_err(js)?;
    if inputs != want {
        return Err(JsError::new(&format!("cannot load the {what}: the model has {inputs} input(s), {want} expected (another model?)")));
    }
    Ok(())
}

/// The learned joint flow network (ONNX bytes of models/joint_flow/joint_flow.onnx).
#[cfg(feature = "tract")]
#[wasm_bindgen(js_name = JointFlow)]
pub struct JsJointFlow {
    inner: crate::joint_flow::JointFlowNet,
}

#[cfg(feature = "tract")]
#[wasm_bindgen(js_class = JointFlow)]
impl JsJointFlow {
    /// Loads the network; throws on corrupt bytes or another model.
    #[wasm_bindgen(constructor)]
    pub fn new(onnx: &[u8]) -> Result<JsJointFlow, JsError> {
        check_inputs("joint flow network", onnx, 3)?;
        Ok(JsJointFlow { inner: crate::joint_flow::JointFlowNet::from_bytes(onnx, 17, 6).map_err(js)? })
    }
}

/// The learned shape flow network (ONNX bytes of models/shape_flow/shape_flow.onnx), planned
/// for the built-in template's vertices.
#[cfg(feature = "tract")]
#[wasm_bindgen(js_name = ShapeFlow)]
pub struct JsShapeFlow {
    inner: crate::shape_flow::ShapeFlowNet,
}

#[cfg(feature = "tract")]
#[wasm_bindgen(js_class = ShapeFlow)]
impl JsShapeFlow {
    /// Loads the network; throws on corrupt bytes or another model.
    #[wasm_bindgen(constructor)]
    pub fn new(onnx: &[u8]) -> Result<JsShapeFlow, JsError> {
        check_inputs("shape flow network", onnx, 5)?;
        Ok(JsShapeFlow { inner: crate::shape_flow::ShapeFlowNet::from_bytes(onnx, 17, 6).map_err(js)? })
    }
}

/// A fitted 4D hand: sample joints and meshes at any time t (seconds).
#[wasm_bindgen(js_name = HandFlow)]
pub struct JsHandFlow {
    inner: HandFlow,
}

#[wasm_bindgen(js_class = HandFlow)]
impl JsHandFlow {
    /// Fits the LPF flow to a per-frame joints JSON document. Throws on malformed JSON, a wrong
    /// joint count, a `null` (NaN) or non-finite coordinate (with its frame, hand and joint), an
    /// fps outside [0.001, 10000] or fewer than two frames with a hand. `autoStride`: the stride
    /// is chosen per input from the fit's residuals (`window_choice`; `stride` must then be absent).
    #[wasm_bindgen(js_name = fitJoints)]
    pub fn fit_joints(
        #[wasm_bindgen(js_name = jointsJson)] joints_json: &str,
        stride: Option<usize>,
        harmonics: Option<usize>,
        #[wasm_bindgen(js_name = autoStride)] auto_stride: Option<bool>,
    ) -> Result<JsHandFlow, JsError> {
        let seq = JointSequence::from_json(joints_json).map_err(js)?;
        let d = FitOptions::default();
        let auto_stride = auto_stride.unwrap_or(false);
        if auto_stride && stride.is_some() {
            return Err(JsError::new("invalid argument: a stride and autoStride together"));
        }
        let opts = FitOptions { stride: stride.unwrap_or(d.stride), harmonics: harmonics.unwrap_or(d.harmonics), auto_stride, ..d };
        // FitOptions multiplies window × stride: keep that product inside wasm32's usize
        if opts.stride > 100_000 {
            return Err(JsError::new(&format!("invalid argument: stride {} is not usable (1 to 5882 with 17 samples a window)", opts.stride)));
        }
        Ok(JsHandFlow { inner: HandFlow::fit_lpf(&seq, &opts).map_err(js)? })
    }

    /// The stride a live stream fits its window at (the package's `createStream`, stride "auto"):
    /// scores each candidate (2–6) by how well its newest window predicts the frames after it and
    /// folds that into `memory`, the stream's exponential averages (a Float64Array of 5, NaN at
    /// first, updated in place), whose lowest wins (`window_choice::ForwardMemory`). Errors as
    /// `fitJoints`, or a `memory` of another length.
    #[wasm_bindgen(js_name = streamStride)]
    pub fn stream_stride(#[wasm_bindgen(js_name = jointsJson)] joints_json: &str, memory: &mut [f64]) -> Result<usize, JsError> {
        let seq = JointSequence::from_json(joints_json).map_err(js)?;
        stream_choice(&seq, memory, true)
    }

    /// A live stream's refit (the package's `createStream`): with `score`, `streamStride` on the
    /// same parse (the newest frame's scores folded into `memory`), else the stride `memory`
    /// already chooses (a refit of frames it has scored); then the LPF fit at that stride.
    /// Errors as `streamStride`.
    #[wasm_bindgen(js_name = fitStream)]
    pub fn fit_stream(#[wasm_bindgen(js_name = jointsJson)] joints_json: &str, memory: &mut [f64], score: bool) -> Result<JsHandFlow, JsError> {
        stream_fit(joints_json, memory, score, None, None, None)
    }

    /// `fitStream` for a learned stream: the learned fit whose translation is the LPF fit at the
    /// stream's chosen stride and whose own stride follows it (`window_choice::learned_stride`).
    /// `refineFrom` (seconds, the document's clock; absent: −∞): the network refines only the
    /// windows ending at or after it (`FitOptions::refine_from`: a stream's newest window).
    #[cfg(feature = "tract")]
    #[wasm_bindgen(js_name = fitStreamLearned)]
    pub fn fit_stream_learned(
        #[wasm_bindgen(js_name = jointsJson)] joints_json: &str,
        memory: &mut [f64],
        score: bool,
        net: &JsJointFlow,
        #[wasm_bindgen(js_name = refineFrom)] refine_from: Option<f64>,
    ) -> Result<JsHandFlow, JsError> {
        stream_fit(joints_json, memory, score, Some(&net.inner), None, refine_from)
    }

    /// `fitStream` for a full stream (`fitStreamLearned` plus the shape flow, at most its stride 3;
    /// `refineFrom` as there).
    #[cfg(feature = "tract")]
    #[wasm_bindgen(js_name = fitStreamFull)]
    pub fn fit_stream_full(
        #[wasm_bindgen(js_name = jointsJson)] joints_json: &str,
        memory: &mut [f64],
        score: bool,
        net: &JsJointFlow,
        shape: &JsShapeFlow,
        #[wasm_bindgen(js_name = refineFrom)] refine_from: Option<f64>,
    ) -> Result<JsHandFlow, JsError> {
        stream_fit(joints_json, memory, score, Some(&net.inner), Some(&shape.inner), refine_from)
    }

    /// "raw": the per-frame joints themselves as a flow (no temporal model; one constant window per
    /// observation, the hands and sides of the fit), what a viewer compares the flows against.
    /// Throws as `fitJoints` does.
    #[wasm_bindgen(js_name = fitRaw)]
    pub fn fit_raw(#[wasm_bindgen(js_name = jointsJson)] joints_json: &str) -> Result<JsHandFlow, JsError> {
        let seq = JointSequence::from_json(joints_json).map_err(js)?;
        Ok(JsHandFlow { inner: HandFlow::fit_raw(&seq, &FitOptions::default()).map_err(js)? })
    }

    /// Fits the learned joint flow: every full-length window's LPF fit refined by the network.
    /// `autoStride`: the stride nearest the network's trained sample spacing up to the LPF
    /// choice for the input (`window_choice::learned_stride`); otherwise 3, the training stride.
    #[cfg(feature = "tract")]
    #[wasm_bindgen(js_name = fitLearned)]
    pub fn fit_learned(
        #[wasm_bindgen(js_name = jointsJson)] joints_json: &str,
        net: &JsJointFlow,
        #[wasm_bindgen(js_name = autoStride)] auto_stride: Option<bool>,
    ) -> Result<JsHandFlow, JsError> {
        let seq = JointSequence::from_json(joints_json).map_err(js)?;
        let opts = FitOptions { auto_stride: auto_stride.unwrap_or(false), ..FitOptions::default() };
        Ok(JsHandFlow { inner: HandFlow::fit(&seq, &opts, Some(&net.inner)).map_err(js)? })
    }

    /// Fits the full model: the learned joint flow, and on every window it refined the shape
    /// flow network's per-vertex displacement flow (sampled by `meshPositions` and the renderer).
    /// `autoStride` as `fitLearned`'s.
    #[cfg(feature = "tract")]
    #[wasm_bindgen(js_name = fitFull)]
    pub fn fit_full(
        #[wasm_bindgen(js_name = jointsJson)] joints_json: &str,
        net: &JsJointFlow,
        shape: &JsShapeFlow,
        #[wasm_bindgen(js_name = autoStride)] auto_stride: Option<bool>,
    ) -> Result<JsHandFlow, JsError> {
        let seq = JointSequence::from_json(joints_json).map_err(js)?;
        let opts = FitOptions { auto_stride: auto_stride.unwrap_or(false), ..FitOptions::default() };
        Ok(JsHandFlow { inner: HandFlow::fit_full(&seq, &opts, Some(&net.inner), Some(&shape.inner)).map_err(js)? })
    }

    /// Whether any window carries shape flow (per-vertex displacement).
    #[wasm_bindgen(js_name = hasShapeFlow)]
    pub fn has_shape_flow(&self) -> bool {
        self.inner.tracks.iter().flat_map(|t| &t.segments).flat_map(|s| &s.windows).any(|w| w.vertices.is_some())
    }

    /// Gives this learned fit's full-length windows the shape flow `from` (a fit with shape flow of
    /// the same hands, whose clock is `offset` seconds ahead) has at their sample times; returns
    /// how many windows were given one (a live `full` stream: the newest joint fit, the shape flow
    /// of the newest fit its worker shaped; crate::shape_transfer). Windows ending before
    /// `refineFrom` (this flow's clock; absent: −∞) stay without, as its fit left them LPF.
    #[wasm_bindgen(js_name = takeShapeFlow)]
    pub fn take_shape_flow(
        &mut self,
        from: &JsHandFlow,
        offset: f64,
        #[wasm_bindgen(js_name = refineFrom)] refine_from: Option<f64>,
    ) -> Result<usize, JsError> {
        self.inner.take_shape_flow(&from.inner, offset, refine_from.unwrap_or(f64::NEG_INFINITY)).map_err(js)
    }

    /// Reads the binary form (`toBytes`; crate::flow_binary), validated as `fromJson` validates.
    #[wasm_bindgen(js_name = fromBytes)]
    pub fn from_bytes(bytes: &[u8]) -> Result<JsHandFlow, JsError> {
        Ok(JsHandFlow { inner: HandFlow::from_bytes(bytes).map_err(js)? })
    }

    /// The binary form: the JSON document's header and its coefficients as raw f32 (about half
    /// the bytes of `toJson`, read with a copy: what a worker posts to the page).
    #[wasm_bindgen(js_name = toBytes)]
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        self.inner.to_bytes()
    }

    /// Reads a HandFlow JSON document.
    #[wasm_bindgen(js_name = fromJson)]
    pub fn from_json(text: &str) -> Result<JsHandFlow, JsError> {
        Ok(JsHandFlow { inner: HandFlow::from_json(text).map_err(js)? })
    }

    /// Writes the HandFlow JSON document.
    #[wasm_bindgen(js_name = toJson)]
    #[must_use]
    pub fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// First time a hand is present (s).
    #[wasm_bindgen(getter, js_name = startTime)]
    #[must_use]
    pub fn start_time(&self) -> f64 {
        self.inner.start_time()
    }

    /// Last time a hand is present (s).
    #[wasm_bindgen(getter, js_name = endTime)]
    #[must_use]
    pub fn end_time(&self) -> f64 {
        self.inner.end_time()
    }

    /// Clip duration (s).
    #[wasm_bindgen(getter)]
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Method that produced the flow ("lpf").
    #[wasm_bindgen(getter)]
    #[must_use]
    pub fn method(&self) -> String {
        self.inner.method.as_str().to_string()
    }

    /// Number of tracked hands.
    #[wasm_bindgen(getter, js_name = trackCount)]
    #[must_use]
    pub fn track_count(&self) -> usize {
        self.inner.tracks.len()
    }

    /// "left" or "right".
    #[wasm_bindgen(js_name = trackHandedness)]
    pub fn track_handedness(&self, track: usize) -> Result<String, JsError> {
        self.inner
            .tracks
            .get(track)
            .map(|t| t.handedness.as_str().to_string())
            .ok_or_else(|| JsError::new(&format!("no track {track} (the flow has {})", self.inner.tracks.len())))
    }

    /// The hands at t as a per-frame JSON object (`{"hands": [...]}`).
    #[wasm_bindgen(js_name = sampleJoints)]
    #[must_use]
    pub fn sample_joints(&self, t: f64) -> String {
        let hands: Vec<_> = self.inner.sample(t).into_iter().map(|h| h.observation).collect();
        frame_json(&hands)
    }

    /// The 21 joints (63 floats) of a track at t; empty when that hand is absent then.
    #[wasm_bindgen(js_name = jointPositions)]
    #[must_use]
    pub fn joint_positions(&self, t: f64, track: usize) -> Float32Array {
        match self.inner.sample_track(track, t) {
            Some(h) => Float32Array::from(bytemuck::cast_slice::<_, f32>(&h.observation.joints)),
            None => Float32Array::new_with_length(0),
        }
    }

    /// Skinned vertex positions (3 × V floats, CPU path) of a track at t; empty when absent.
    #[wasm_bindgen(js_name = meshPositions)]
    pub fn mesh_positions(&self, t: f64, track: usize) -> Result<Float32Array, JsError> {
        let Some(h) = self.inner.sample_track(track, t) else { return Ok(Float32Array::new_with_length(0)) };
        let tmpl = HandTemplate::builtin_ref(h.observation.handedness);
        let mut p = vec![0.0; 3 * tmpl.vertex_count()];
        self.inner.mesh(tmpl, &h, &mut p, None).map_err(js)?;
        Ok(Float32Array::from(&p[..]))
    }

    /// Positions and unit normals of a track at t in one skinning pass: `6 × V` floats, the
    /// `3 × V` positions first; empty when absent.
    pub fn mesh(&self, t: f64, track: usize) -> Result<Float32Array, JsError> {
        let Some(h) = self.inner.sample_track(track, t) else { return Ok(Float32Array::new_with_length(0)) };
        let tmpl = HandTemplate::builtin_ref(h.observation.handedness);
        let v = tmpl.vertex_count();
        let mut out = vec![0.0; 6 * v];
        let (p, n) = out.split_at_mut(3 * v);
        self.inner.mesh(tmpl, &h, p, Some(n)).map_err(js)?;
        Ok(Float32Array::from(&out[..]))
    }

    /// The bone palette of a track at t: 20 column-major 4×4 matrices (320 floats), bone `b`
    /// mapping the template's canonical vertices (`templatePositions`) to the posed hand, so
    /// `Σ wᵢ Mᵢ · p` (skin indices and weights of the template) is `meshPositions` without shape
    /// flow. For a three.js `SkinnedMesh` with identity bind matrices and bone inverses. Empty when
    /// the hand is absent at t.
    #[wasm_bindgen(js_name = boneMatrices)]
    pub fn bone_matrices(&self, t: f64, track: usize) -> Result<Float32Array, JsError> {
        let Some(h) = self.inner.sample_track(track, t) else { return Ok(Float32Array::new_with_length(0)) };
        let bones = self.inner.bones(&h).map_err(js)?;
        let m: Vec<f32> = bones.iter().flat_map(|b| b.to_mat4().to_cols_array()).collect();
        Ok(Float32Array::from(&m[..]))
    }

    /// The shape flow of a track at t in bind space (3 × V floats): added to `templatePositions`
    /// before skinning with `boneMatrices`, it gives `meshPositions` (shape flow included); what a
    /// three.js `SkinnedMesh` needs for the full hand. Zeros without shape flow, empty when absent.
    #[wasm_bindgen(js_name = bindDisplacements)]
    pub fn bind_displacements(&self, t: f64, track: usize) -> Result<Float32Array, JsError> {
        let Some(h) = self.inner.sample_track(track, t) else { return Ok(Float32Array::new_with_length(0)) };
        let tmpl = HandTemplate::builtin_ref(h.observation.handedness);
        let mut d = vec![0.0; 3 * tmpl.vertex_count()];
        self.inner.bind_displacements(tmpl, &h, &mut d).map_err(js)?;
        Ok(Float32Array::from(&d[..]))
    }

    /// Unit vertex normals (3 × V floats) of a track at t; empty when absent.
    #[wasm_bindgen(js_name = meshNormals)]
    pub fn mesh_normals(&self, t: f64, track: usize) -> Result<Float32Array, JsError> {
        let Some(h) = self.inner.sample_track(track, t) else { return Ok(Float32Array::new_with_length(0)) };
        let tmpl = HandTemplate::builtin_ref(h.observation.handedness);
        let mut p = vec![0.0; 3 * tmpl.vertex_count()];
        let mut n = vec![0.0; 3 * tmpl.vertex_count()];
        self.inner.mesh(tmpl, &h, &mut p, Some(&mut n)).map_err(js)?;
        Ok(Float32Array::from(&n[..]))
    }
}

/// Ψ: MediaPipe's palm + landmark models in tract, with tracking across frames.
#[cfg(feature = "tract")]
#[wasm_bindgen(js_name = HandTracker)]
pub struct JsHandTracker {
    inner: crate::psi::HandTracker,
}

#[cfg(feature = "tract")]
#[wasm_bindgen(js_class = HandTracker)]
impl JsHandTracker {
    /// A tracker from the ONNX bytes of the palm and landmark models. `staticMode` detects palms
    /// on every frame (photos); `mirrored` says the frames are a selfie view; `maxHands` (2) is
    /// clamped to 1..=4; `redetectEvery` (1, MediaPipe's) spaces out the search for more hands
    /// while one is tracked (clamped to 1..=30) and `redetectMax` (none: no back-off) lets that
    /// interval double after each search that found no new hand, up to that many frames (clamped
    /// to 1..=120; `TrackerOptions::redetect_max`). The camera: `hfovDeg` (60, in (1, 179)) or
    /// `intrinsics` `[fx, fy, cx, cy, width, height]` (pixels of frames of that size; any frame
    /// size then scales them), which the metric joints are placed through. Throws on corrupt,
    /// truncated or swapped model bytes and on a bad camera.
    // parameters carry camelCase JS names (`js_name`), which the generated .d.ts shows
    #[wasm_bindgen(constructor)]
    pub fn new(
        palm: &[u8],
        landmark: &[u8],
        #[wasm_bindgen(js_name = staticMode)] static_mode: Option<bool>,
        mirrored: Option<bool>,
        #[wasm_bindgen(js_name = maxHands)] max_hands: Option<usize>,
        #[wasm_bindgen(js_name = redetectEvery)] redetect_every: Option<u32>,
        #[wasm_bindgen(js_name = hfovDeg)] hfov_deg: Option<f32>,
        intrinsics: Option<Vec<f32>>,
        #[wasm_bindgen(js_name = redetectMax)] redetect_max: Option<u32>,
    ) -> Result<JsHandTracker, JsError> {
        let camera = camera_model(hfov_deg, intrinsics.as_deref()).map_err(|e| JsError::new(&format!("HandTracker: {e}")))?;
        let d = crate::psi::TrackerOptions::default();
        let opts = crate::psi::TrackerOptions {
            static_mode: static_mode.unwrap_or(false),
            mirrored: mirrored.unwrap_or(false),
            max_hands: max_hands.unwrap_or(d.max_hands).clamp(1, 4),
            redetect_every: redetect_every.unwrap_or(d.redetect_every).clamp(1, 30),
            redetect_max: redetect_max.map_or(d.redetect_max, |m| m.clamp(1, 120)),
            camera,
            ..d
        };
        Ok(JsHandTracker { inner: crate::psi::HandTracker::from_bytes(palm, landmark, opts).map_err(js)? })
    }

    /// Processes one RGBA frame (e.g. `ImageData.data`); returns JSON
    /// `{"hands": [{"handedness", "score", "handedness_score", "image_landmarks", "joints"}]}`.
    #[wasm_bindgen(js_name = processRgba)]
    pub fn process_rgba(&mut self, width: u32, height: u32, rgba: &[u8]) -> Result<String, JsError> {
        let hands = self.inner.process_rgba(width, height, rgba).map_err(js)?;
        let hands: Vec<_> = hands
            .iter()
            .map(|h| {
                serde_json::json!({
                    "handedness": h.handedness.as_str(),
                    "score": h.score,
                    "handedness_score": h.handedness_score,
                    "image_landmarks": h.image_landmarks,
                    "joints": h.joints.iter().map(|j| j.to_array()).collect::<Vec<_>>(),
                })
            })
            .collect();
        Ok(serde_json::json!({ "hands": hands }).to_string())
    }

    /// Model runs of the last frame: `[palm runs, landmark runs]`.
    #[wasm_bindgen(js_name = lastRuns)]
    #[must_use]
    pub fn last_runs(&self) -> Vec<u32> {
        let t = self.inner.last_timing();
        vec![t.palm_runs, t.landmark_runs]
    }

    /// Forgets tracked hands (after a seek or a new video).
    pub fn reset(&mut self) {
        self.inner.reset();
    }

    /// Defers the palm search past the frame's answer while a hand is tracked
    /// (`psi::TrackerOptions::defer_search`): `searchDue()` then says a frame's search is waiting,
    /// and `search()` runs it (a worker, after posting that frame's hands).
    #[wasm_bindgen(js_name = setDeferSearch)]
    pub fn set_defer_search(&mut self, on: bool) {
        let opts = crate::psi::TrackerOptions { defer_search: on, ..self.inner.options().clone() };
        self.inner.set_options(opts);
    }

    /// Whether a deferred palm search waits for `search()`.
    #[wasm_bindgen(js_name = searchDue)]
    #[must_use]
    pub fn search_due(&self) -> bool {
        self.inner.search_due()
    }

    /// Runs a deferred palm search (`psi::HandTracker::search`): the number of hands it added
    /// (tracked from the next frame on), or -1 when none was due.
    pub fn search(&mut self) -> Result<i32, JsError> {
        Ok(self.inner.search().map_err(js)?.map_or(-1, |n| i32::try_from(n).unwrap_or(i32::MAX)))
    }

    /// Where the hands will be in the next frame (`psi::HandTracker::predict`): 63 floats per hand,
    /// 21 joints × (x, y, z) in metres in the camera frame (as `processRgba`'s `joints`), e.g. a
    /// flow sampled at the next frame's capture time. The next `processRgba` looks for each hand
    /// there first. A length that is not a multiple of 63, or more than 4 hands, is an error.
    pub fn predict(&mut self, joints: &[f32]) -> Result<(), JsError> {
        if joints.len() % 63 != 0 || joints.len() > 4 * 63 {
            return Err(JsError::new(&format!("predict takes 63 floats per hand (at most 4 hands), got {}", joints.len())));
        }
        let hands: Vec<[glam::Vec3; 21]> = joints.chunks_exact(63).map(|h| std::array::from_fn(|j| glam::Vec3::from_slice(&h[3 * j..3 * j + 3]))).collect();
        self.inner.predict(&hands);
        Ok(())
    }
}

/// The tracker's camera from its JS options: `hfov_deg` or `intrinsics` `[fx, fy, cx, cy, width,
/// height]` (pixels of frames of that size), neither = 60°.
fn camera_model(hfov_deg: Option<f32>, intrinsics: Option<&[f32]>) -> Result<crate::camera::CameraModel, String> {
    use crate::camera::{CameraModel, Intrinsics};
    match (hfov_deg, intrinsics) {
        (Some(_), Some(_)) => Err("give hfovDeg or intrinsics, not both".into()),
        (None, None) => Ok(CameraModel::default()),
        (Some(f), None) => CameraModel::fov(f),
        (None, Some(k)) => {
            let &[fx, fy, cx, cy, w, h] = k else {
                return Err(format!("intrinsics are [fx, fy, cx, cy, width, height], got {} numbers", k.len()));
            };
            let whole = |v: f32| v.is_finite() && (1.0..=16_777_216.0).contains(&v) && v.fract() == 0.0;
            if !(whole(w) && whole(h)) {
                return Err(format!("the intrinsics' frame size must be whole pixels, got {w}×{h}"));
            }
            CameraModel::from_pixels(Intrinsics { fx, fy, cx, cy }, w as u32, h as u32)
        }
    }
}

/// The intrinsics `[fx, fy, cx, cy]` (pixels) a tracker made with `hfovDeg` or `intrinsics` (as
/// `HandTracker`'s) places the joints of a `width × height` frame through.
#[wasm_bindgen(js_name = cameraIntrinsics)]
pub fn camera_intrinsics(
    width: u32,
    height: u32,
    #[wasm_bindgen(js_name = hfovDeg)] hfov_deg: Option<f32>,
    intrinsics: Option<Vec<f32>>,
) -> Result<Vec<f32>, JsError> {
    if width == 0 || height == 0 {
        return Err(JsError::new("cameraIntrinsics needs a positive frame size"));
    }
    let k = camera_model(hfov_deg, intrinsics.as_deref()).map_err(|e| JsError::new(&e))?.intrinsics(width, height);
    Ok(vec![k.fx, k.fy, k.cx, k.cy])
}

/// Metric joints in the camera frame from a hand landmark model's outputs, as `HandTracker` makes
/// them: `world` (63 floats: 21 world landmarks, metres, image orientation) translated by the `T`
/// that best projects them onto `image` (63 floats: 21 × [x px, y px, z], z unused) through a
/// pinhole of `hfovDeg` (60) horizontal field of view centred on a `width × height` image, then
/// each joint put on its own image ray at its placed depth. Returns 63 floats.
#[wasm_bindgen(js_name = placeJoints)]
pub fn place_joints(
    world: &[f32],
    image: &[f32],
    width: u32,
    height: u32,
    #[wasm_bindgen(js_name = hfovDeg)] hfov_deg: Option<f32>,
) -> Result<Float32Array, JsError> {
    use crate::camera::{place_or_fallback, Intrinsics, DEFAULT_HFOV_DEG};
    if world.len() != 63 || image.len() != 63 {
        return Err(JsError::new(&format!("placeJoints needs 63 world and 63 image floats, got {} and {}", world.len(), image.len())));
    }
    if width == 0 || height == 0 {
        return Err(JsError::new("placeJoints needs a positive image size"));
    }
    let hfov = hfov_deg.unwrap_or(DEFAULT_HFOV_DEG);
    if !(hfov.is_finite() && hfov > 1.0 && hfov < 179.0) {
        return Err(JsError::new(&format!("hfovDeg must be in (1, 179) degrees, got {hfov}")));
    }
    if let Some(i) = world.iter().chain(image).position(|v| !v.is_finite()) {
        return Err(JsError::new(&format!("placeJoints: value {i} is not a finite number")));
    }
    let w: [[f32; 3]; 21] = std::array::from_fn(|i| [world[3 * i], world[3 * i + 1], world[3 * i + 2]]);
    let im: [[f32; 3]; 21] = std::array::from_fn(|i| [image[3 * i], image[3 * i + 1], image[3 * i + 2]]);
    let k = Intrinsics::from_fov(width, height, hfov);
    let joints = place_or_fallback(&w, &im, &k);
    Ok(Float32Array::from(bytemuck::cast_slice::<_, f32>(&joints)))
}

/// One ONNX model in tract, for benchmarks and diagnostics: runs on a constant input.
#[cfg(feature = "tract")]
#[wasm_bindgen(js_name = ModelBench)]
pub struct JsModelBench {
    model: crate::psi::models::OnnxModel,
    input: Vec<f32>,
}

#[cfg(feature = "tract")]
#[wasm_bindgen(js_class = ModelBench)]
impl JsModelBench {
    /// Loads a model with one `[1, side, side, 3]` input and `outputs` outputs.
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8], side: usize, outputs: usize) -> Result<JsModelBench, JsError> {
        if side == 0 || side > 1024 || outputs == 0 || outputs > 64 {
            return Err(JsError::new(&format!("ModelBench takes side 1..=1024 and outputs 1..=64, got {side} and {outputs}")));
        }
        let model = crate::psi::models::OnnxModel::from_bytes("bench", bytes, side, outputs).map_err(js)?;
        Ok(JsModelBench { model, input: vec![0.5; side * side * 3] })
    }

    /// Runs once; returns the first output's first value (so the work cannot be skipped).
    pub fn run(&self) -> Result<f32, JsError> {
        let out = self.model.run(self.input.clone()).map_err(js)?;
        Ok(out.first().and_then(|o| o.first()).copied().unwrap_or(0.0))
    }

    /// Whether models loaded from now on use this build's 4×8 matrix-product kernel
    /// (`crate::wasm_matmul`, on by default) rather than tract's own 8×8.
    /// For benchmarks (`bench/psi_builds.mjs` with `DIR@8x8`): a model keeps the kernel it was loaded with.
    #[wasm_bindgen(js_name = setMatmulKernel)]
    pub fn set_matmul_kernel(on: bool) {
        crate::wasm_matmul::set_enabled(on);
    }

    /// The matrix-product kernel tract would pick now for an f32 product `m × k` by `k × n`.
    #[wasm_bindgen(js_name = matmulKernel)]
    pub fn matmul_kernel(m: usize, k: usize, n: usize) -> Option<String> {
        crate::wasm_matmul::kernel_for(m, k, n)
    }

    /// Times every node of the optimised plan over `iterations` runs (after a warm-up) with
    /// `performance.now()`: a JSON array of `{id, op, name, input_shape, output_shape, ms}`, ms the
    /// mean per run (bench/profile_psi.mjs).
    pub fn profile(&self, iterations: usize) -> Result<String, JsError> {
        if iterations == 0 || iterations > 10_000 {
            return Err(JsError::new(&format!("ModelBench.profile takes 1..=10000 iterations, got {iterations}")));
        }
        let nodes = self.model.profile(iterations, performance_now).map_err(js)?;
        serde_json::to_string(&nodes).map_err(|e| JsError::new(&e.to_string()))
    }
}

#[cfg(feature = "tract")]
#[wasm_bindgen]
extern "C" {
    /// `performance.now()`: in browsers, workers and Node (a global there since Node 16).
    #[wasm_bindgen(js_namespace = performance, js_name = now)]
    fn performance_now() -> f64;
}

/// WebGL2 renderer of a HandFlow on a canvas.
#[wasm_bindgen(js_name = Renderer)]
pub struct JsRenderer {
    inner: gl::Renderer,
}

#[wasm_bindgen(js_class = Renderer)]
impl JsRenderer {
    /// Creates a renderer; throws when the canvas has no WebGL2.
    #[wasm_bindgen(constructor)]
    pub fn new(canvas: &web_sys::HtmlCanvasElement) -> Result<JsRenderer, JsError> {
        Ok(JsRenderer { inner: gl::Renderer::new(canvas).map_err(js)? })
    }

    /// Shows this flow (a copy is kept; the JS object may be freed).
    #[wasm_bindgen(js_name = setFlow)]
    pub fn set_flow(&mut self, flow: &JsHandFlow) -> Result<(), JsError> {
        self.inner.set_flow(flow.inner.clone()).map_err(js)
    }

    /// Orbit camera: yaw, pitch (radians), distance (metres).
    #[wasm_bindgen(js_name = setView)]
    pub fn set_view(&mut self, yaw: f32, pitch: f32, distance: f32) {
        self.inner.set_view(yaw, pitch, distance);
    }

    /// Draws through the estimator's pinhole camera (horizontal field of view in degrees, 60 by
    /// default) on a transparent background, for overlaying the video; `setView` leaves it.
    #[wasm_bindgen(js_name = setCameraOverlay)]
    pub fn set_camera_overlay(&mut self, #[wasm_bindgen(js_name = hfovDeg)] hfov_deg: Option<f32>) {
        self.inner.set_camera_overlay(hfov_deg.unwrap_or(60.0));
    }

    /// Replaces the albedo texture: `rgba` (Uint8Array or `ImageData.data`) holds 4 × width ×
    /// height bytes, rows top first; UV (u, v) shows pixel (u·width, v·height) from the top-left
    /// (glTF UVs, no flip). Throws on a zero size, a side over `maxTextureSize` or a wrong byte
    /// count, keeping the current texture.
    #[wasm_bindgen(js_name = setTexture)]
    pub fn set_texture(&mut self, width: u32, height: u32, rgba: &[u8]) -> Result<(), JsError> {
        self.inner.set_texture(width, height, rgba).map_err(js)
    }

    /// Albedo from the texture (once one is set) or the skin tone (the default); lighting is the
    /// same either way. Both hands.
    #[wasm_bindgen(js_name = setTextureEnabled)]
    pub fn set_texture_enabled(&mut self, on: bool) {
        self.inner.set_texture_enabled(on);
    }

    /// Whether the texture is switched on.
    #[wasm_bindgen(getter, js_name = textureEnabled)]
    #[must_use]
    pub fn texture_enabled(&self) -> bool {
        self.inner.texture_enabled()
    }

    /// `[width, height]` of the texture set by `setTexture`; empty before.
    #[wasm_bindgen(js_name = textureSize)]
    #[must_use]
    pub fn texture_size(&self) -> Vec<u32> {
        self.inner.texture_size().map_or_else(Vec::new, |(w, h)| vec![w, h])
    }

    /// The GPU's `MAX_TEXTURE_SIZE`: the largest side `setTexture` takes.
    #[wasm_bindgen(getter, js_name = maxTextureSize)]
    #[must_use]
    pub fn max_texture_size(&self) -> u32 {
        self.inner.max_texture_size()
    }

    /// The view-projection matrix of the current view and canvas size (16 floats, column-major):
    /// clip = M · (x, y, z, 1) for a world point (e.g. from `capturePositions`).
    #[wasm_bindgen(js_name = viewProjection)]
    #[must_use]
    pub fn view_projection(&self) -> Float32Array {
        Float32Array::from(&self.inner.view_projection().to_cols_array()[..])
    }

    /// Joints and bones drawn over the mesh.
    #[wasm_bindgen(setter, js_name = showJoints)]
    pub fn set_show_joints(&mut self, on: bool) {
        self.inner.show_joints = on;
    }

    /// Draws the hands at t; returns how many were drawn.
    pub fn draw(&mut self, t: f64) -> Result<usize, JsError> {
        self.inner.draw(t).map_err(js)
    }

    /// The GPU path's vertex positions of a track at t (transform feedback), 3 × V floats.
    #[wasm_bindgen(js_name = capturePositions)]
    pub fn capture_positions(&mut self, t: f64, track: usize) -> Result<Float32Array, JsError> {
        let v = self.inner.capture_positions(t, track).map_err(js)?;
        Ok(Float32Array::from(&v[..]))
    }
}
