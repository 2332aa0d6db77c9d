#version 300 es
// Fragment shader of the transform-feedback capture program (rasterisation is discarded).
precision highp float;
out vec4 frag;
void main() { frag = vec4(1.0); }
