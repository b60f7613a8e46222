// Thick anti-aliased line segments of constant pixel width: six vertices
// (two triangles) per segment of a polyline.
//
// Segment i joins points i and i+1 of the polyline. The quad is expanded in
// pixel space around the segment; the fragment shader computes the analytic
// coverage of a capsule (round caps, so joins are round too). A zero-length
// segment is a disc: that is how markers are drawn.
//
// How a vertex gets its two points is the entry point's job, in one of two
// files appended after this one: line_pulled.wgsl reads them from a storage
// buffer (one plain draw of 6·n vertices: the fast path, and the only one
// that is fast on CPU rasterizers, which run instances one by one), or
// line_instanced.wgsl gets them as per-instance vertex attributes (for
// adapters without storage buffers in vertex shaders).

// `Draw` and its binding come from draw.wgsl, prepended by the renderer.

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    // Fragment position in the segment frame, pixels: x along, y across.
    @location(0) seg_px: vec2<f32>,
    @location(1) @interpolate(flat) len_px: f32,
    @location(2) @interpolate(flat) color: vec4<f32>,
    // Arc length at the segment start, pixels (for dashes).
    @location(3) @interpolate(flat) s0_px: f32,
};

const PEN_UP: u32 = 256u;
const AA_MARGIN_PX: f32 = 1.0;

fn px_from_clip(c: vec4<f32>) -> vec2<f32> {
    return (c.xy / c.w * 0.5 + vec2<f32>(0.5)) * draw.viewport_px;
}

// Vertex `corner_index` (0..6) of the quad of segment a→b; `a_style` and
// `a_arc` belong to the first point.
fn segment_vertex(
    corner_index: u32,
    a_pos: vec2<f32>,
    a_style: u32,
    b_pos: vec2<f32>,
    a_arc: f32,
) -> VertexOut {
    var out: VertexOut;
    let a_px = px_from_clip(draw.clip_from_local * vec4<f32>(a_pos, 0.0, 1.0));
    let b_px = px_from_clip(draw.clip_from_local * vec4<f32>(b_pos, 0.0, 1.0));
    let ab = b_px - a_px;
    let len = length(ab);
    var dir = vec2<f32>(1.0, 0.0);
    if (len > 1e-4) {
        dir = ab / len;
    }
    let nrm = vec2<f32>(-dir.y, dir.x);
    let r = 0.5 * draw.width_px + AA_MARGIN_PX;

    // Two triangles: corners (along, across) in {0,1} x {-1,1}.
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0),
    );
    let corner = corners[corner_index];
    let along = mix(-r, len + r, corner.x);
    let across = corner.y * r;
    let p_px = a_px + dir * along + nrm * across;

    out.clip = vec4<f32>(p_px / draw.viewport_px * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
    if ((a_style & PEN_UP) != 0u) {
        // Degenerate, outside the clip volume: nothing is rasterised.
        out.clip = vec4<f32>(-2.0, -2.0, 0.0, 1.0);
    }
    out.seg_px = vec2<f32>(along, across);
    out.len_px = len;
    out.s0_px = a_arc * draw.dash.y;
    out.color = select(draw.color, draw.palette[min(a_style & 0xffu, 3u)], draw.use_palette != 0u);
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Distance to the segment [0, len] x {0}.
    let dx = max(max(-in.seg_px.x, in.seg_px.x - in.len_px), 0.0);
    let dist = length(vec2<f32>(dx, in.seg_px.y));
    var coverage = clamp(0.5 * draw.width_px + 0.5 - dist, 0.0, 1.0);
    // Dashes. `select`, not `if`: lavapipe recompiles a shader whenever a
    // uniform that decides a branch changes ("uniform inlining"), which cost
    // ~18 ms a frame with the on-disk shader cache and ~600 ms without it.
    // No branch in these shaders may depend on a uniform alone.
    let period = max(draw.dash.x, 1e-6);
    let on = period * draw.dash.z;
    let phase = (in.s0_px + clamp(in.seg_px.x, 0.0, in.len_px)) % period;
    let dash = clamp(min(phase, on - phase) + 0.5, 0.0, 1.0);
    coverage *= select(1.0, dash, draw.dash.x > 0.0);
    if (coverage <= 0.0) {
        discard;
    }
    return vec4<f32>(in.color.rgb, in.color.a * coverage);
}
