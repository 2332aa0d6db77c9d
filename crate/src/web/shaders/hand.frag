#version 300 es
// Hand fragment shader: two-sided Lambert with a key and a fill light. The albedo is the skin
// tone, or (u_textured) the texture at the template's UV: glTF UVs (top-left origin), the
// texture's rows uploaded top first, so no v flip here. The texture's alpha blends it over the
// skin tone. Lighting is the same either way.
precision highp float;
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
uniform vec3 u_color;
uniform vec3 u_eye;
uniform sampler2D u_albedo;
uniform bool u_textured;
out vec4 frag;
void main() {
    vec3 n = normalize(v_normal);
    vec3 view = normalize(u_eye - v_world);
    if (dot(n, view) < 0.0) n = -n;
    vec3 albedo = u_color;
    if (u_textured) {
        vec4 tex = texture(u_albedo, v_uv);
        albedo = mix(u_color, tex.rgb, tex.a);
    }
    vec3 key = normalize(vec3(0.4, -0.8, -0.6));
    vec3 fill = normalize(vec3(-0.6, 0.3, -0.4));
    float d = 0.25 + 0.65 * max(dot(n, key), 0.0) + 0.25 * max(dot(n, fill), 0.0);
    float rim = pow(1.0 - max(dot(n, view), 0.0), 3.0) * 0.25;
    frag = vec4(albedo * d + rim, 1.0);
}
