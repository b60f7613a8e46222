// Entry point for line.wgsl on adapters without vertex storage buffers: one
// instance per segment. The same vertex buffer is bound at slot 0 and, offset
// by one point, at slot 1, so instance i sees points i and i+1.

@vertex
fn vs_main(
    @builtin(vertex_index) vi: u32,
    @location(0) a_pos: vec2<f32>,
    @location(1) a_style: u32,
    @location(2) b_pos: vec2<f32>,
    @location(3) a_arc: f32,
) -> VertexOut {
    return segment_vertex(vi, a_pos, a_style, b_pos, a_arc);
}
