// Entry point for line.wgsl that pulls the points from a storage buffer:
// vertex v belongs to segment v / 6, so one plain draw of 6·n vertices draws
// n segments. Must match `LinePoint` in src/render/lod.rs (16 bytes).

struct LinePoint {
    pos: vec2<f32>,
    // Palette index (low 8 bits) and flags (PEN_UP).
    style: u32,
    // Arc length from the polyline start, f32 bits.
    arc_bits: u32,
};

@group(1) @binding(0) var<storage, read> points: array<LinePoint>;

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> VertexOut {
    let segment = vi / 6u;
    let a = points[segment];
    let b = points[segment + 1u];
    return segment_vertex(vi % 6u, a.pos, a.style, b.pos, bitcast<f32>(a.arc_bits));
}
