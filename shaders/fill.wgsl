// Filled triangles (robot chassis, wheels, switching set), one colour per draw.
// Edges are smoothed by MSAA where available and covered by outlines drawn on top.

struct Draw {
    clip_from_local: mat4x4<f32>,
    color: vec4<f32>,
    viewport_px: vec2<f32>,
    width_px: f32,
    use_palette: u32,
    palette: array<vec4<f32>, 4>,
    dash: vec4<f32>,
};

@group(0) @binding(0) var<uniform> draw: Draw;

@vertex
fn vs_main(@location(0) pos: vec2<f32>) -> @builtin(position) vec4<f32> {
    return draw.clip_from_local * vec4<f32>(pos, 0.0, 1.0);
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    return draw.color;
}
