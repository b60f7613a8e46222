// The per-draw uniform block shared by line.wgsl and fill.wgsl; the renderer
// prepends this file to both. Must match `DrawUniform` in src/render/gpu.rs.

struct Draw {
    clip_from_local: mat4x4<f32>,
    color: vec4<f32>,
    // Size of the viewport in pixels.
    viewport_px: vec2<f32>,
    // Full line width in pixels.
    width_px: f32,
    // 1: colour from palette[style & 0xff], 0: uniform colour.
    use_palette: u32,
    palette: array<vec4<f32>, 4>,
    // x: dash period in pixels (0: solid), y: pixels per local unit (for the
    // arc length stored with each point), z: fraction of the period drawn.
    dash: vec4<f32>,
};

@group(0) @binding(0) var<uniform> draw: Draw;
