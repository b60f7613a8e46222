// Composites a trail cache (a view-sized texture holding trail segments drawn
// earlier, premultiplied alpha on transparent) over the current view. One
// triangle covers the viewport; each fragment loads its own texel, so the
// copy is exact (no filtering). Blending: One, OneMinusSrcAlpha.

@group(0) @binding(0) var cache: texture_2d<f32>;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    // 0..1 across the viewport, y down (texture rows).
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> VertexOut {
    // (-1,-1), (3,-1), (-1,3): covers the viewport.
    let ndc = vec2<f32>(f32(vi == 1u) * 4.0 - 1.0, f32(vi == 2u) * 4.0 - 1.0);
    var out: VertexOut;
    out.clip = vec4<f32>(ndc, 0.0, 1.0);
    out.uv = vec2<f32>(0.5 * ndc.x + 0.5, 0.5 - 0.5 * ndc.y);
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(cache, 0));
    let texel = vec2<i32>(clamp(floor(in.uv * size), vec2<f32>(0.0), size - vec2<f32>(1.0)));
    return textureLoad(cache, texel, 0);
}
