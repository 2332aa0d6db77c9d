#version 300 es
// Hand vertex shader: Fourier shape flow + linear blend skinning at the uniform time.
// Pose flow: the bone palette u_bones of this t (from the sampled joint flow, computed on the
// CPU: 20 matrices). Shape flow: per-vertex Fourier coefficients of a displacement, read from
// u_coeffs (two window slots), evaluated here at the windows' clip times and blended.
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
uniform int u_texels;           // ceil(3(2N+1)/4)
uniform int u_harmonics;        // N
uniform vec2 u_tau;             // clip time τ of the two blended windows
uniform vec2 u_weight;          // their weights (0 = unused)
uniform ivec2 u_slot;           // texture slot of each window
uniform bool u_has_shape;

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;

const int VERTS_PER_ROW = 128;
const float PI = 3.14159265358979;

vec3 shape_flow(int slot, float tau) {
    float c[100];
    int row = slot * u_rows_per_slot + gl_VertexID / VERTS_PER_ROW;
    int col = (gl_VertexID % VERTS_PER_ROW) * u_texels;
    for (int k = 0; k < 25; k++) {
        if (k >= u_texels) break;
        vec4 t = texelFetch(u_coeffs, ivec2(col + k, row), 0);
        c[4 * k] = t.x; c[4 * k + 1] = t.y; c[4 * k + 2] = t.z; c[4 * k + 3] = t.w;
    }
    int n = u_harmonics;
    int m = 2 * n + 1;
    float z = tau - 0.5;
    vec3 r = vec3(c[0], c[m], c[2 * m]);
    for (int k = 1; k <= 16; k++) {
        if (k > n) break;
        float a = float(k) * PI * z;
        float cs = cos(a);
        float sn = sin(a);
        r.x += c[k] * cs + c[n + k] * sn;
        r.y += c[m + k] * cs + c[m + n + k] * sn;
        r.z += c[2 * m + k] * cs + c[2 * m + n + k] * sn;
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
