#version 300 es
// Hand fragment shader: two-sided Lambert with a key and a fill light, skin tone.
precision highp float;
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
uniform vec3 u_color;
uniform vec3 u_eye;
out vec4 frag;
void main() {
    vec3 n = normalize(v_normal);
    vec3 view = normalize(u_eye - v_world);
    if (dot(n, view) < 0.0) n = -n;
    vec3 key = normalize(vec3(0.4, -0.8, -0.6));
    vec3 fill = normalize(vec3(-0.6, 0.3, -0.4));
    float d = 0.25 + 0.65 * max(dot(n, key), 0.0) + 0.25 * max(dot(n, fill), 0.0);
    float rim = pow(1.0 - max(dot(n, view), 0.0), 3.0) * 0.25;
    frag = vec4(u_color * d + rim, 1.0);
}
