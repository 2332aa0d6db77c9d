#version 300 es
// Hand vertex shader: Fourier shape flow + linear blend skinning at the uniform time.
// Pose flow: the bone palette u_bones of this t (from the sampled joint flow, computed on the
// CPU: 20 matrices). Shape flow: per-vertex Fourier coefficients of a displacement, read from
// u_coeffs (two window slots), evaluated here at the windows' clip times and blended. A vertex's
// 2N+1 texels hold one basis function each (RGB = its x, y, z coefficients), so the series is
// summed straight from the fetches (no local array: on GPUs a dynamically indexed one spills to
// scratch memory). cos/sin are called per harmonic: the angle-addition recurrence was no faster in
// SwiftShader and multiplied its trig error by k (GPU vs CPU 3.7e-6 m instead of 7e-7 m).
// Must agree with crate::skinning::skin + HandFlow::mesh (checked by a transform-feedback test).
precision highp float;
precision highp int;
precision highp sampler2D;

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec4 a_bones;
layout(location = 4) in vec4 a_weights;

uniform mat4 u_bones[20];
uniform mat4 u_view_proj;
uniform sampler2D u_coeffs;     // RGBA32F, VERTS_PER_ROW vertices per row, u_texels texels each
uniform int u_rows_per_slot;
uniform int u_texels;           // 2N+1: texel j = (x, y, z) coefficients of basis function j
uniform int u_harmonics;        // N
uniform vec2 u_tau;             // clip time τ of the two blended windows
uniform vec2 u_weight;          // their weights (0 = unused)
uniform ivec2 u_slot;           // texture slot of each window
uniform bool u_has_shape;

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;

const int VERTS_PER_ROW = 32;
const float PI = 3.14159265358979;

vec3 shape_flow(int slot, float tau) {
    int row = slot * u_rows_per_slot + gl_VertexID / VERTS_PER_ROW;
    int col = (gl_VertexID % VERTS_PER_ROW) * u_texels;
    int n = u_harmonics;
    float z = tau - 0.5;
    vec3 r = texelFetch(u_coeffs, ivec2(col, row), 0).xyz;
    for (int k = 1; k <= 16; k++) {
        if (k > n) break;
        float a = float(k) * PI * z;
        r += texelFetch(u_coeffs, ivec2(col + k, row), 0).xyz * cos(a)
           + texelFetch(u_coeffs, ivec2(col + n + k, row), 0).xyz * sin(a);
    }
    return r;
}

void main() {
    mat4 skin = a_weights.x * u_bones[int(a_bones.x)]
              + a_weights.y * u_bones[int(a_bones.y)]
              + a_weights.z * u_bones[int(a_bones.z)]
              + a_weights.w * u_bones[int(a_bones.w)];
    vec3 p = (skin * vec4(a_position, 1.0)).xyz;
    if (u_has_shape) {
        if (u_weight.x > 0.0) p += u_weight.x * shape_flow(u_slot.x, u_tau.x);
        if (u_weight.y > 0.0) p += u_weight.y * shape_flow(u_slot.y, u_tau.y);
    }
    v_world = p;
    v_normal = mat3(skin) * a_normal;
    v_uv = a_uv;
    gl_Position = u_view_proj * vec4(p, 1.0);
}
