// Filled triangles (robot chassis, wheels, switching set), one colour per draw.
// Edges are smoothed by MSAA where available and covered by outlines drawn on top.

// `Draw` and its binding come from draw.wgsl, prepended by the renderer.

@vertex
fn vs_main(@location(0) pos: vec2<f32>) -> @builtin(position) vec4<f32> {
    return draw.clip_from_local * vec4<f32>(pos, 0.0, 1.0);
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    return draw.color;
}
