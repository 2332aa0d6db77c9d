//! WebGL2 renderer: the canonical hands live on the GPU and the vertex shader does the work.
//!
//! Uploaded once per hand side: canonical positions, normals, UVs, bone indices and weights,
//! triangles. Per frame the CPU samples the joint flow at t (21 joints per hand), turns it into
//! the 20-bone palette (`HandFlow::bones`) and sets uniforms; the vertex shader evaluates the
//! per-vertex Fourier shape flow (coefficients in an RGBA32F texture holding the two windows that
//! are blended at t; only a track with shape flow gets one, 0.6–1.5 MB, the others share a 1×1
//! placeholder that the shader never reads) and applies linear blend skinning. No vertex is
//! touched on the CPU, so playback at any frame rate costs 20 matrices per hand. `capture_positions` reads the same
//! vertex shader's output back through transform feedback, to check it against the CPU path.
//!
//! Texture transfer: the template's UVs (attribute 2, `a_uv`) go to the fragment shader, which
//! takes its albedo from an RGBA8 texture (`set_texture`, mipmapped, trilinear) when
//! `set_texture_enabled(true)`, else the skin tone; lighting is the same either way. A texture
//! painted on the canonical hand therefore moves with every reconstructed hand, at every t and in
//! every sequence (left hands mirror the template, texture included). UV convention: glTF's
//! (top-left origin), rows uploaded top first without a flip; see [`super::texture`].

use crate::flow::{HandFlow, HandSample};
use crate::skeleton::{bone_child, bone_parent, NUM_BONES};
use crate::template::{HandTemplate, Handedness};
use crate::texture::{self, TextureError};
use glam::{Mat4, Vec3};
use thiserror::Error;
use wasm_bindgen::{JsCast, JsValue};
use web_sys::{
    HtmlCanvasElement, WebGl2RenderingContext as Gl, WebGlBuffer, WebGlProgram, WebGlShader, WebGlTexture, WebGlTransformFeedback, WebGlUniformLocation,
    WebGlVertexArrayObject,
};

/// Errors of the rendering layer.
#[derive(Debug, Error)]
pub enum GlError {
    /// The canvas gives no WebGL2 context.
    #[error("WebGL2 is not available on this canvas ({0})")]
    NoWebGl2(String),
    /// A shader did not compile.
    #[error("shader {name} does not compile: {log}")]
    Shader {
        /// Which shader.
        name: &'static str,
        /// The driver's log.
        log: String,
    },
    /// A program did not link.
    #[error("program {name} does not link: {log}")]
    Link {
        /// Which program.
        name: &'static str,
        /// The driver's log.
        log: String,
    },
    /// A GL object could not be created (context lost?).
    #[error("could not create a WebGL {0} (is the context lost?)")]
    Resource(&'static str),
    /// A texture upload was refused.
    #[error("texture upload failed: {0}")]
    Upload(String),
    /// An albedo texture of the wrong size (zero, over `MAX_TEXTURE_SIZE`, or a byte count that
    /// is not 4 × width × height).
    #[error(transparent)]
    Texture(#[from] TextureError),
    /// The flow does not fit the renderer.
    #[error(transparent)]
    Core(#[from] crate::error::Error),
}

/// Vertices per row of a shape-flow texture: a vertex takes 2N+1 texels (one per basis function,
/// RGB = its x, y, z coefficients), so a row is at most 32 × 33 = 1056 texels wide for N = 16
/// (within WebGL2's guaranteed 2048).
const VERTS_PER_ROW: usize = 32;

struct Mesh {
    vao: WebGlVertexArrayObject,
    index_count: i32,
    vertex_count: i32,
}

struct TrackGpu {
    /// The shape-flow coefficients of two windows (`None`: the track has no shape flow).
    texture: Option<WebGlTexture>,
    slots: [Option<(usize, usize)>; 2],
}

/// A WebGL2 renderer of a [`HandFlow`].
pub struct Renderer {
    gl: Gl,
    hand: WebGlProgram,
    capture: WebGlProgram,
    lines: WebGlProgram,
    meshes: [Mesh; 2],
    line_vao: WebGlVertexArrayObject,
    line_buf: WebGlBuffer,
    feedback: WebGlTransformFeedback,
    feedback_buf: WebGlBuffer,
    flow: Option<HandFlow>,
    tracks: Vec<TrackGpu>,
    /// 1×1 RGBA32F texture bound to the coefficient sampler for hands without shape flow (the
    /// shader reads it only when `u_has_shape`, but a sampler wants a complete texture bound).
    no_shape: WebGlTexture,
    rows_per_slot: usize,
    texels: usize,
    target: Vec3,
    yaw: f32,
    pitch: f32,
    distance: f32,
    /// `Some(hfov)`: draw through the estimator's camera (overlay on the video), else orbit.
    overlay_hfov: Option<f32>,
    /// Albedo texture (a 1×1 white one until `set_texture`).
    albedo: WebGlTexture,
    /// Size of the albedo texture set by `set_texture` (`None`: none set yet).
    albedo_size: Option<(u32, u32)>,
    /// Albedo from the texture (when one is set) instead of the skin tone.
    texture_enabled: bool,
    /// The GPU's `MAX_TEXTURE_SIZE`.
    max_texture_size: u32,
    /// `TEXTURE_MAX_ANISOTROPY_EXT` to use (1: the extension is missing).
    anisotropy: f32,
    /// Draw the joints and bones over the mesh.
    pub show_joints: bool,
    /// Uniform locations by (program, name), looked up once: `getUniformLocation` per uniform per
    /// draw was ~10 ms a frame of command-buffer round trips on a loaded 2-core machine (trace in
    /// BENCHMARKS.md).
    uniforms: std::cell::RefCell<std::collections::HashMap<(u8, &'static str), Option<WebGlUniformLocation>>>,
}

fn compile(gl: &Gl, kind: u32, src: &str, name: &'static str) -> Result<WebGlShader, GlError> {
    let s = gl.create_shader(kind).ok_or(GlError::Resource("shader"))?;
    gl.shader_source(&s, src);
    gl.compile_shader(&s);
    if gl.get_shader_parameter(&s, Gl::COMPILE_STATUS).as_bool() != Some(true) {
        return Err(GlError::Shader { name, log: gl.get_shader_info_log(&s).unwrap_or_default() });
    }
    Ok(s)
}

fn link(gl: &Gl, vs: &str, fs: &str, name: &'static str, feedback: Option<&str>) -> Result<WebGlProgram, GlError> {
    let p = gl.create_program().ok_or(GlError::Resource("program"))?;
    gl.attach_shader(&p, &compile(gl, Gl::VERTEX_SHADER, vs, name)?);
    gl.attach_shader(&p, &compile(gl, Gl::FRAGMENT_SHADER, fs, name)?);
    if let Some(varying) = feedback {
        let names = js_sys::Array::of1(&JsValue::from_str(varying));
        gl.transform_feedback_varyings(&p, &names, Gl::INTERLEAVED_ATTRIBS);
    }
    gl.link_program(&p);
    if gl.get_program_parameter(&p, Gl::LINK_STATUS).as_bool() != Some(true) {
        return Err(GlError::Link { name, log: gl.get_program_info_log(&p).unwrap_or_default() });
    }
    Ok(p)
}

fn buffer(gl: &Gl, target: u32, bytes: &[u8], usage: u32) -> Result<WebGlBuffer, GlError> {
    let b = gl.create_buffer().ok_or(GlError::Resource("buffer"))?;
    gl.bind_buffer(target, Some(&b));
    gl.buffer_data_with_u8_array(target, bytes, usage);
    Ok(b)
}

fn upload_mesh(gl: &Gl, t: &HandTemplate) -> Result<Mesh, GlError> {
    let vao = gl.create_vertex_array().ok_or(GlError::Resource("vertex array"))?;
    gl.bind_vertex_array(Some(&vao));
    let bones: Vec<[f32; 4]> = t.bone_indices().iter().map(|b| b.map(f32::from)).collect();
    let attribs: [(&[u8], i32); 5] = [
        (bytemuck::cast_slice(t.positions()), 3),
        (bytemuck::cast_slice(t.normals()), 3),
        (bytemuck::cast_slice(t.uvs()), 2),
        (bytemuck::cast_slice(&bones), 4),
        (bytemuck::cast_slice(t.bone_weights()), 4),
    ];
    for (loc, (bytes, size)) in attribs.iter().enumerate() {
        buffer(gl, Gl::ARRAY_BUFFER, bytes, Gl::STATIC_DRAW)?;
        gl.enable_vertex_attrib_array(loc as u32);
        gl.vertex_attrib_pointer_with_i32(loc as u32, *size, Gl::FLOAT, false, 0, 0);
    }
    let idx: Vec<u16> = t.triangles().iter().flatten().map(|&i| i as u16).collect();
    buffer(gl, Gl::ELEMENT_ARRAY_BUFFER, bytemuck::cast_slice(&idx), Gl::STATIC_DRAW)?;
    gl.bind_vertex_array(None);
    Ok(Mesh { vao, index_count: idx.len() as i32, vertex_count: t.vertex_count() as i32 })
}

/// Texture unit of the albedo texture (unit 0 holds the shape-flow coefficients).
const ALBEDO_UNIT: u32 = 1;
/// `TEXTURE_MAX_ANISOTROPY_EXT` and `MAX_TEXTURE_MAX_ANISOTROPY_EXT` (EXT_texture_filter_anisotropic).
const TEXTURE_MAX_ANISOTROPY: u32 = 0x84FE;
const MAX_TEXTURE_MAX_ANISOTROPY: u32 = 0x84FF;

/// A mipmapped RGBA8 texture from top-row-first pixels (validated by the caller).
fn albedo_texture(gl: &Gl, width: u32, height: u32, rgba: &[u8], anisotropy: f32) -> Result<WebGlTexture, GlError> {
    let tex = gl.create_texture().ok_or(GlError::Resource("texture"))?;
    gl.active_texture(Gl::TEXTURE0 + ALBEDO_UNIT);
    gl.bind_texture(Gl::TEXTURE_2D, Some(&tex));
    let levels = texture::mip_levels(width, height) as i32;
    gl.tex_storage_2d(Gl::TEXTURE_2D, levels, Gl::RGBA8, width as i32, height as i32);
    // rows top first, as given (glTF UVs: v = 0 is the top row), tightly packed, straight alpha
    gl.pixel_storei(Gl::UNPACK_FLIP_Y_WEBGL, 0);
    gl.pixel_storei(Gl::UNPACK_PREMULTIPLY_ALPHA_WEBGL, 0);
    gl.pixel_storei(Gl::UNPACK_ALIGNMENT, 1);
    let result = gl.tex_sub_image_2d_with_i32_and_i32_and_u32_and_type_and_opt_u8_array(
        Gl::TEXTURE_2D,
        0,
        0,
        0,
        width as i32,
        height as i32,
        Gl::RGBA,
        Gl::UNSIGNED_BYTE,
        Some(rgba),
    );
    gl.pixel_storei(Gl::UNPACK_ALIGNMENT, 4);
    if let Err(e) = result {
        gl.delete_texture(Some(&tex));
        gl.active_texture(Gl::TEXTURE0);
        return Err(GlError::Upload(format!("{e:?}")));
    }
    gl.generate_mipmap(Gl::TEXTURE_2D);
    gl.tex_parameteri(Gl::TEXTURE_2D, Gl::TEXTURE_MIN_FILTER, Gl::LINEAR_MIPMAP_LINEAR as i32);
    gl.tex_parameteri(Gl::TEXTURE_2D, Gl::TEXTURE_MAG_FILTER, Gl::LINEAR as i32);
    gl.tex_parameteri(Gl::TEXTURE_2D, Gl::TEXTURE_WRAP_S, Gl::CLAMP_TO_EDGE as i32);
    gl.tex_parameteri(Gl::TEXTURE_2D, Gl::TEXTURE_WRAP_T, Gl::CLAMP_TO_EDGE as i32);
    if anisotropy > 1.0 {
        gl.tex_parameterf(Gl::TEXTURE_2D, TEXTURE_MAX_ANISOTROPY, anisotropy);
    }
    gl.active_texture(Gl::TEXTURE0);
    Ok(tex)
}

/// An RGBA32F texture of `width × height` texels (unfiltered) for shape-flow coefficients.
fn coefficient_texture(gl: &Gl, width: i32, height: i32) -> Result<WebGlTexture, GlError> {
    let texture = gl.create_texture().ok_or(GlError::Resource("texture"))?;
    gl.bind_texture(Gl::TEXTURE_2D, Some(&texture));
    for p in [Gl::TEXTURE_MIN_FILTER, Gl::TEXTURE_MAG_FILTER] {
        gl.tex_parameteri(Gl::TEXTURE_2D, p, Gl::NEAREST as i32);
    }
    gl.tex_storage_2d(Gl::TEXTURE_2D, 1, Gl::RGBA32F, width, height);
    Ok(texture)
}

fn side_index(side: Handedness) -> usize {
    match side {
        Handedness::Left => 0,
        Handedness::Right => 1,
    }
}

impl Renderer {
    /// A renderer on a canvas (WebGL2 required).
    pub fn new(canvas: &HtmlCanvasElement) -> Result<Self, GlError> {
        let ctx = canvas
            .get_context("webgl2")
            .map_err(|e| GlError::NoWebGl2(format!("{e:?}")))?
            .ok_or_else(|| GlError::NoWebGl2("getContext('webgl2') returned null".into()))?;
        let gl: Gl = ctx.dyn_into().map_err(|_| GlError::NoWebGl2("not a WebGL2RenderingContext".into()))?;
        let vs = include_str!("shaders/hand.vert");
        let hand = link(&gl, vs, include_str!("shaders/hand.frag"), "hand", None)?;
        let capture = link(&gl, vs, include_str!("shaders/capture.frag"), "capture", Some("v_world"))?;
        let lines = link(&gl, include_str!("shaders/lines.vert"), include_str!("shaders/lines.frag"), "lines", None)?;
        let meshes = [upload_mesh(&gl, HandTemplate::builtin_ref(Handedness::Left))?, upload_mesh(&gl, HandTemplate::builtin_ref(Handedness::Right))?];
        let line_vao = gl.create_vertex_array().ok_or(GlError::Resource("vertex array"))?;
        gl.bind_vertex_array(Some(&line_vao));
        let line_buf = buffer(&gl, Gl::ARRAY_BUFFER, &[0u8; 12], Gl::DYNAMIC_DRAW)?;
        gl.enable_vertex_attrib_array(0);
        gl.vertex_attrib_pointer_with_i32(0, 3, Gl::FLOAT, false, 0, 0);
        gl.bind_vertex_array(None);
        let feedback = gl.create_transform_feedback().ok_or(GlError::Resource("transform feedback"))?;
        let v = HandTemplate::builtin_ref(Handedness::Right).vertex_count();
        let feedback_buf = buffer(&gl, Gl::ARRAY_BUFFER, &vec![0u8; v * 12], Gl::DYNAMIC_READ)?;
        gl.bind_buffer(Gl::ARRAY_BUFFER, None);
        let max_texture_size = gl.get_parameter(Gl::MAX_TEXTURE_SIZE).ok().and_then(|v| v.as_f64()).map_or(2048, |v| v as u32); // WebGL2 guarantees at least 2048
        let anisotropy = match gl.get_extension("EXT_texture_filter_anisotropic") {
            Ok(Some(_)) => gl.get_parameter(MAX_TEXTURE_MAX_ANISOTROPY).ok().and_then(|v| v.as_f64()).map_or(1.0, |m| m.min(8.0) as f32),
            _ => 1.0,
        };
        let albedo = albedo_texture(&gl, 1, 1, &[255; 4], 1.0)?;
        let no_shape = coefficient_texture(&gl, 1, 1)?;
        Ok(Renderer {
            gl,
            hand,
            capture,
            lines,
            meshes,
            line_vao,
            line_buf,
            feedback,
            feedback_buf,
            flow: None,
            tracks: Vec::new(),
            no_shape,
            rows_per_slot: v.div_ceil(VERTS_PER_ROW),
            texels: 2 * crate::fourier::DEFAULT_HARMONICS + 1,
            target: Vec3::new(0.0, 0.0, 0.5),
            yaw: 0.0,
            pitch: 0.0,
            distance: 0.5,
            overlay_hfov: None,
            albedo,
            albedo_size: None,
            texture_enabled: false,
            max_texture_size,
            anisotropy,
            show_joints: true,
            uniforms: Default::default(),
        })
    }

    /// Replaces the flow that is drawn; allocates a shape-flow texture for each track that has
    /// shape flow (a track without gets none). A flow whose shape flow does not fit the template
    /// is refused and the current flow stays.
    pub fn set_flow(&mut self, flow: HandFlow) -> Result<(), GlError> {
        let v = HandTemplate::builtin_ref(Handedness::Right).vertex_count();
        for w in flow.tracks.iter().flat_map(|t| &t.segments).flat_map(|s| &s.windows) {
            if let Some(vf) = w.vertices.as_ref().filter(|vf| vf.points() != v) {
                return Err(crate::error::Error::Argument(format!("shape flow has {} points, the template {v} vertices", vf.points())).into());
            }
        }
        let gl = &self.gl;
        for t in self.tracks.drain(..) {
            gl.delete_texture(t.texture.as_ref());
        }
        // until every texture is made (a failure leaves no flow, so nothing indexes a missing track)
        self.flow = None;
        self.texels = flow.basis.per_coord();
        let width = (VERTS_PER_ROW * self.texels) as i32;
        let height = (2 * self.rows_per_slot) as i32;
        for tr in &flow.tracks {
            let shape = tr.segments.iter().flat_map(|s| &s.windows).any(|w| w.vertices.is_some());
            let texture = if shape { Some(coefficient_texture(gl, width, height)?) } else { None };
            self.tracks.push(TrackGpu { texture, slots: [None, None] });
        }
        // orbit around the mean wrist of the clip
        let mut sum = Vec3::ZERO;
        let mut n = 0.0;
        for k in 0..=10 {
            let t = flow.start_time() + (flow.end_time() - flow.start_time()) * f64::from(k) / 10.0;
            for h in flow.sample(t) {
                sum += h.observation.joints[9];
                n += 1.0;
            }
        }
        if n > 0.0 {
            self.target = sum / n;
        }
        self.flow = Some(flow);
        Ok(())
    }

    /// Replaces the albedo texture: `rgba` is `4 × width × height` bytes, rows top first (as in
    /// `ImageData`); UV (u, v) shows pixel (u·width, v·height) from the top-left (glTF UVs). The
    /// alpha channel blends the texture over the skin tone. A refused image (zero size, a side
    /// over `MAX_TEXTURE_SIZE`, a wrong byte count) leaves the current texture in place.
    pub fn set_texture(&mut self, width: u32, height: u32, rgba: &[u8]) -> Result<(), GlError> {
        texture::validate(width, height, rgba.len(), self.max_texture_size)?;
        let tex = albedo_texture(&self.gl, width, height, rgba, self.anisotropy)?;
        self.gl.delete_texture(Some(&self.albedo));
        self.albedo = tex;
        self.albedo_size = Some((width, height));
        Ok(())
    }

    /// Albedo from the texture (`true`, once one is set) or the skin tone (`false`, the default).
    pub fn set_texture_enabled(&mut self, on: bool) {
        self.texture_enabled = on;
    }

    /// Whether the texture is switched on (see [`Renderer::set_texture_enabled`]).
    #[must_use]
    pub fn texture_enabled(&self) -> bool {
        self.texture_enabled
    }

    /// Size of the texture set by [`Renderer::set_texture`], if any.
    #[must_use]
    pub fn texture_size(&self) -> Option<(u32, u32)> {
        self.albedo_size
    }

    /// The GPU's `MAX_TEXTURE_SIZE` (the largest side `set_texture` takes).
    #[must_use]
    pub fn max_texture_size(&self) -> u32 {
        self.max_texture_size
    }

    /// The view-projection matrix `draw` uses now (column-major), for mapping world points to
    /// pixels: clip = M · (x, y, z, 1).
    #[must_use]
    pub fn view_projection(&self) -> Mat4 {
        self.camera().0
    }

    /// The flow being drawn.
    #[must_use]
    pub fn flow(&self) -> Option<&HandFlow> {
        self.flow.as_ref()
    }

    /// Orbit camera: yaw and pitch (radians) around the hands' centre, distance in metres.
    pub fn set_view(&mut self, yaw: f32, pitch: f32, distance: f32) {
        if yaw.is_finite() && pitch.is_finite() && distance.is_finite() {
            self.overlay_hfov = None;
            self.yaw = yaw;
            self.pitch = pitch.clamp(-1.5, 1.5);
            self.distance = distance.clamp(0.05, 5.0);
        }
    }

    /// Draws through a pinhole camera at the origin (x right, y down, z forward) with this
    /// horizontal field of view, on a transparent background: the mesh lands on the video the
    /// estimator saw (same intrinsics as `psi::camera`). `set_view` returns to the orbit view.
    pub fn set_camera_overlay(&mut self, hfov_deg: f32) {
        if hfov_deg.is_finite() && hfov_deg > 1.0 && hfov_deg < 179.0 {
            self.overlay_hfov = Some(hfov_deg);
        }
    }

    fn camera(&self) -> (Mat4, Vec3) {
        let (w, h) = (self.gl.drawing_buffer_width().max(1), self.gl.drawing_buffer_height().max(1));
        if let Some(hfov) = self.overlay_hfov {
            let aspect = w as f32 / h as f32;
            let vfov = 2.0 * ((hfov.to_radians() / 2.0).tan() / aspect).atan();
            let flip = Mat4::from_diagonal(glam::Vec4::new(1.0, -1.0, -1.0, 1.0));
            return (glam::camera::rh::proj::opengl::perspective(vfov, aspect, 0.01, 20.0) * flip, Vec3::ZERO);
        }
        let rot = glam::Quat::from_rotation_y(self.yaw) * glam::Quat::from_rotation_x(self.pitch);
        // camera frame: x right, y down, z forward; the default eye is the camera's side
        let eye = self.target + rot * Vec3::new(0.0, 0.0, -self.distance);
        let view = glam::camera::rh::view::look_at_mat4(eye, self.target, rot * Vec3::NEG_Y);
        let proj = glam::camera::rh::proj::opengl::perspective(45f32.to_radians(), w as f32 / h as f32, 0.01, 20.0);
        (proj * view, eye)
    }

    fn loc(&self, p: &WebGlProgram, name: &'static str) -> Option<WebGlUniformLocation> {
        // the renderer's three programs are linked once and never change
        let which = if p == &self.hand {
            0
        } else if p == &self.lines {
            1
        } else {
            2
        };
        if let Some(l) = self.uniforms.borrow().get(&(which, name)) {
            return l.clone();
        }
        let l = self.gl.get_uniform_location(p, name);
        self.uniforms.borrow_mut().insert((which, name), l.clone());
        l
    }

    /// Makes sure the windows of `hand`'s blend are in the texture; returns their slots.
    fn ensure_slots(&mut self, hand: &HandSample) -> Result<[i32; 2], GlError> {
        let flow = self.flow.as_ref().expect("set");
        let seg = &flow.tracks[hand.track].segments[hand.segment];
        let want: Vec<(usize, usize)> = (0..2).map(|k| (hand.segment, hand.blend.windows[k])).collect();
        let mut slots = [0i32; 2];
        for k in 0..2 {
            let gpu = &self.tracks[hand.track];
            if let Some(s) = gpu.slots.iter().position(|s| *s == Some(want[k])) {
                slots[k] = s as i32;
                continue;
            }
            // a slot the other needed window does not occupy
            let other = want[1 - k];
            let s = if gpu.slots[0] == Some(other) { 1 } else { 0 };
            let Some(vf) = seg.windows[want[k].1].vertices.as_ref() else {
                slots[k] = s as i32;
                continue;
            };
            let width = VERTS_PER_ROW * self.texels;
            let mut data = vec![0f32; width * self.rows_per_slot * 4];
            // a vertex's coefficients are [x: 2N+1, y: 2N+1, z: 2N+1]; texel j holds basis j's (x, y, z)
            let m = flow.basis.per_coord();
            for (v, c) in vf.coeffs().chunks_exact(3 * m).enumerate() {
                let at = ((v / VERTS_PER_ROW) * width + (v % VERTS_PER_ROW) * self.texels) * 4;
                for j in 0..m {
                    data[at + 4 * j..at + 4 * j + 3].copy_from_slice(&[c[j], c[m + j], c[2 * m + j]]);
                }
            }
            let gl = &self.gl;
            // a window with shape flow has a track texture (set_flow made one)
            let texture = gpu.texture.as_ref().ok_or(GlError::Resource("shape-flow texture"))?;
            gl.bind_texture(Gl::TEXTURE_2D, Some(texture));
            // WebGL wants a Float32Array for FLOAT data (a Uint8Array view is refused)
            let view = js_sys::Float32Array::from(&data[..]);
            gl.tex_sub_image_2d_with_i32_and_i32_and_u32_and_type_and_opt_array_buffer_view(
                Gl::TEXTURE_2D,
                0,
                0,
                (s * self.rows_per_slot) as i32,
                width as i32,
                self.rows_per_slot as i32,
                Gl::RGBA,
                Gl::FLOAT,
                Some(&view),
            )
            .map_err(|e| GlError::Upload(format!("{e:?}")))?;
            self.tracks[hand.track].slots[s] = Some(want[k]);
            slots[k] = s as i32;
        }
        Ok(slots)
    }

    /// Sets the hand program's per-hand uniforms; returns the mesh to draw.
    fn bind_hand(&mut self, prog: &WebGlProgram, hand: &HandSample) -> Result<usize, GlError> {
        let flow = self.flow.as_ref().expect("set");
        let bones = flow.bones(hand)?;
        let palette: Vec<f32> = bones.iter().flat_map(|b| b.to_mat4().to_cols_array()).collect();
        let seg = &flow.tracks[hand.track].segments[hand.segment];
        let mut weight = [0f32; 2];
        let mut tau = [0f32; 2];
        let mut any_shape = false;
        for k in 0..2 {
            let w = &seg.windows[hand.blend.windows[k]];
            tau[k] = w.tau(hand.time) as f32;
            if w.vertices.is_some() {
                weight[k] = hand.blend.weights[k];
                any_shape |= weight[k] > 0.0;
            }
        }
        let side = side_index(flow.tracks[hand.track].handedness);
        let harmonics = flow.basis.harmonics() as i32;
        let slots = if any_shape { self.ensure_slots(hand)? } else { [0, 1] };
        let gl = &self.gl;
        gl.use_program(Some(prog));
        gl.uniform_matrix4fv_with_f32_array(self.loc(prog, "u_bones").as_ref(), false, &palette);
        gl.active_texture(Gl::TEXTURE0);
        gl.bind_texture(Gl::TEXTURE_2D, Some(self.tracks[hand.track].texture.as_ref().unwrap_or(&self.no_shape)));
        gl.uniform1i(self.loc(prog, "u_coeffs").as_ref(), 0);
        gl.uniform1i(self.loc(prog, "u_rows_per_slot").as_ref(), self.rows_per_slot as i32);
        gl.uniform1i(self.loc(prog, "u_texels").as_ref(), self.texels as i32);
        gl.uniform1i(self.loc(prog, "u_harmonics").as_ref(), harmonics);
        gl.uniform2f(self.loc(prog, "u_tau").as_ref(), tau[0], tau[1]);
        gl.uniform2f(self.loc(prog, "u_weight").as_ref(), weight[0], weight[1]);
        gl.uniform2i(self.loc(prog, "u_slot").as_ref(), slots[0], slots[1]);
        gl.uniform1i(self.loc(prog, "u_has_shape").as_ref(), i32::from(any_shape));
        Ok(side)
    }

    /// Draws every hand present at `t`; returns how many were drawn.
    pub fn draw(&mut self, t: f64) -> Result<usize, GlError> {
        let (vp, eye) = self.camera();
        let gl = self.gl.clone();
        gl.viewport(0, 0, gl.drawing_buffer_width(), gl.drawing_buffer_height());
        if self.overlay_hfov.is_some() {
            gl.clear_color(0.0, 0.0, 0.0, 0.0);
        } else {
            gl.clear_color(0.07, 0.08, 0.11, 1.0);
        }
        gl.clear(Gl::COLOR_BUFFER_BIT | Gl::DEPTH_BUFFER_BIT);
        gl.enable(Gl::DEPTH_TEST);
        let Some(flow) = self.flow.as_ref() else { return Ok(0) };
        let hands = flow.sample(t);
        let prog = self.hand.clone();
        let mut lines: Vec<f32> = Vec::new();
        let mut points: Vec<f32> = Vec::new();
        for hand in &hands {
            let side = self.bind_hand(&prog, hand)?;
            gl.uniform_matrix4fv_with_f32_array(self.loc(&prog, "u_view_proj").as_ref(), false, &vp.to_cols_array());
            gl.uniform3f(self.loc(&prog, "u_eye").as_ref(), eye.x, eye.y, eye.z);
            let color = if side == 1 { [0.93, 0.72, 0.6] } else { [0.85, 0.66, 0.58] };
            gl.uniform3f(self.loc(&prog, "u_color").as_ref(), color[0], color[1], color[2]);
            gl.active_texture(Gl::TEXTURE0 + ALBEDO_UNIT);
            gl.bind_texture(Gl::TEXTURE_2D, Some(&self.albedo));
            gl.active_texture(Gl::TEXTURE0);
            gl.uniform1i(self.loc(&prog, "u_albedo").as_ref(), ALBEDO_UNIT as i32);
            let textured = self.texture_enabled && self.albedo_size.is_some();
            gl.uniform1i(self.loc(&prog, "u_textured").as_ref(), i32::from(textured));
            let mesh = &self.meshes[side];
            gl.bind_vertex_array(Some(&mesh.vao));
            gl.draw_elements_with_i32(Gl::TRIANGLES, mesh.index_count, Gl::UNSIGNED_SHORT, 0);
            let j = &hand.observation.joints;
            points.extend(j.iter().flat_map(|p| p.to_array()));
            for b in 0..NUM_BONES {
                lines.extend(j[bone_parent(b)].to_array());
                lines.extend(j[bone_child(b)].to_array());
            }
        }
        gl.bind_vertex_array(None);
        if self.show_joints && !points.is_empty() {
            gl.disable(Gl::DEPTH_TEST);
            let lp = self.lines.clone();
            gl.use_program(Some(&lp));
            gl.uniform_matrix4fv_with_f32_array(self.loc(&lp, "u_view_proj").as_ref(), false, &vp.to_cols_array());
            gl.bind_vertex_array(Some(&self.line_vao));
            gl.bind_buffer(Gl::ARRAY_BUFFER, Some(&self.line_buf));
            let all: Vec<f32> = lines.iter().chain(&points).copied().collect();
            gl.buffer_data_with_u8_array(Gl::ARRAY_BUFFER, bytemuck::cast_slice(&all), Gl::DYNAMIC_DRAW);
            gl.uniform1f(self.loc(&lp, "u_point_size").as_ref(), 6.0);
            gl.uniform3f(self.loc(&lp, "u_color").as_ref(), 0.35, 0.8, 1.0);
            gl.draw_arrays(Gl::LINES, 0, (lines.len() / 3) as i32);
            gl.uniform3f(self.loc(&lp, "u_color").as_ref(), 1.0, 1.0, 1.0);
            gl.draw_arrays(Gl::POINTS, (lines.len() / 3) as i32, (points.len() / 3) as i32);
            gl.bind_vertex_array(None);
            gl.enable(Gl::DEPTH_TEST);
        }
        Ok(hands.len())
    }

    /// The vertex shader's world positions of `track` at `t`, read back (3 × V floats; empty
    /// when the track has no hand at t).
    pub fn capture_positions(&mut self, t: f64, track: usize) -> Result<Vec<f32>, GlError> {
        let Some(flow) = self.flow.as_ref() else { return Ok(Vec::new()) };
        let Some(hand) = flow.sample_track(track, t) else { return Ok(Vec::new()) };
        let prog = self.capture.clone();
        let side = self.bind_hand(&prog, &hand)?;
        let gl = self.gl.clone();
        let mesh = &self.meshes[side];
        gl.bind_vertex_array(Some(&mesh.vao));
        gl.enable(Gl::RASTERIZER_DISCARD);
        gl.bind_transform_feedback(Gl::TRANSFORM_FEEDBACK, Some(&self.feedback));
        gl.bind_buffer_base(Gl::TRANSFORM_FEEDBACK_BUFFER, 0, Some(&self.feedback_buf));
        gl.begin_transform_feedback(Gl::POINTS);
        gl.draw_arrays(Gl::POINTS, 0, mesh.vertex_count);
        gl.end_transform_feedback();
        gl.bind_buffer_base(Gl::TRANSFORM_FEEDBACK_BUFFER, 0, None);
        gl.bind_transform_feedback(Gl::TRANSFORM_FEEDBACK, None);
        gl.disable(Gl::RASTERIZER_DISCARD);
        gl.bind_vertex_array(None);
        let mut bytes = vec![0u8; mesh.vertex_count as usize * 12];
        gl.bind_buffer(Gl::ARRAY_BUFFER, Some(&self.feedback_buf));
        gl.get_buffer_sub_data_with_i32_and_u8_array(Gl::ARRAY_BUFFER, 0, &mut bytes);
        gl.bind_buffer(Gl::ARRAY_BUFFER, None);
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }
}
