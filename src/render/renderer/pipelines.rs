//! Pipeline creation: lines (pulled or instanced, with a 1x copy for trail
//! caches), fills and the trail-cache composite.

use super::*;

pub(super) const DRAW_WGSL: &str = include_str!("../../../shaders/draw.wgsl");
pub(super) const LINE_WGSL: &str = include_str!("../../../shaders/line.wgsl");
pub(super) const LINE_PULLED_WGSL: &str = include_str!("../../../shaders/line_pulled.wgsl");
pub(super) const LINE_INSTANCED_WGSL: &str = include_str!("../../../shaders/line_instanced.wgsl");
pub(super) const FILL_WGSL: &str = include_str!("../../../shaders/fill.wgsl");
pub(super) const COMPOSITE_WGSL: &str = include_str!("../../../shaders/composite.wgsl");

impl Renderer {
    /// Creates pipelines for `target_format` with `sample_count` MSAA samples
    /// (1 disables MSAA; lines are anti-aliased analytically either way), with
    /// the fastest [`LinePath`] the adapter supports.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target_format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        Self::with_line_path(device, queue, target_format, sample_count, LinePath::Pulled)
    }

    /// Like [`Renderer::new`], preferring `line_path`. `Pulled` falls back to
    /// `Instanced` where the adapter has no storage buffers in vertex shaders
    /// (some OpenGL ES drivers); [`Renderer::line_path`] tells which is used.
    pub fn with_line_path(
        device: &wgpu::Device,
        _queue: &wgpu::Queue,
        target_format: wgpu::TextureFormat,
        sample_count: u32,
        line_path: LinePath,
    ) -> Self {
        let sample_count = sample_count.max(1);
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("intertrack draw uniforms"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: NonZeroU64::new(std::mem::size_of::<DrawUniform>() as u64),
                },
                count: None,
            }],
        });
        let uniform_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("intertrack draw uniforms"),
            size: UNIFORM_SLOT * MAX_DRAWS as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("intertrack draw uniforms"),
            layout: &bind_group_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &uniform_buffer,
                    offset: 0,
                    size: NonZeroU64::new(std::mem::size_of::<DrawUniform>() as u64),
                }),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("intertrack"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let fill_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("fill.wgsl"),
            source: wgpu::ShaderSource::Wgsl(format!("{DRAW_WGSL}\n{FILL_WGSL}").into()),
        });
        let point_stride = std::mem::size_of::<LinePoint>() as u64;
        let this_point = [
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x2,
                offset: 0,
                shader_location: 0,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Uint32,
                offset: 8,
                shader_location: 1,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32,
                offset: 12,
                shader_location: 3,
            },
        ];
        let next_point = [wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x2,
            offset: 0,
            shader_location: 2,
        }];
        let line_buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: point_stride,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &this_point,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: point_stride,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &next_point,
            }),
        ];
        let fill_attr = [wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x2,
            offset: 0,
            shader_location: 0,
        }];
        let fill_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: 8,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &fill_attr,
        })];
        let targets = [Some(wgpu::ColorTargetState {
            format: target_format,
            blend: Some(wgpu::BlendState::ALPHA_BLENDING),
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let make_with = |label,
                         layout: &wgpu::PipelineLayout,
                         module: &wgpu::ShaderModule,
                         buffers: &[Option<wgpu::VertexBufferLayout>],
                         sample_count: u32,
                         targets: &[Option<wgpu::ColorTargetState>]| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState {
                    count: sample_count,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let make_n = |label,
                      layout: &wgpu::PipelineLayout,
                      module: &wgpu::ShaderModule,
                      buffers: &[Option<wgpu::VertexBufferLayout>],
                      sample_count: u32| {
            make_with(label, layout, module, buffers, sample_count, &targets)
        };
        let make =
            |label, layout, module, buffers| make_n(label, layout, module, buffers, sample_count);
        let line_module = |entry: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("line.wgsl"),
                source: wgpu::ShaderSource::Wgsl(
                    format!("{DRAW_WGSL}\n{LINE_WGSL}\n{entry}").into(),
                ),
            })
        };
        // The pulled path, where the device takes it: validation errors (no
        // storage buffers in vertex shaders) are caught and mean "fall back".
        let pulled = (line_path == LinePath::Pulled
            && device.limits().max_storage_buffers_per_shader_stage > 0)
            .then(|| {
                let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
                let points_layout =
                    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                        label: Some("intertrack line points"),
                        entries: &[wgpu::BindGroupLayoutEntry {
                            binding: 0,
                            visibility: wgpu::ShaderStages::VERTEX,
                            ty: wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Storage { read_only: true },
                                has_dynamic_offset: false,
                                min_binding_size: None,
                            },
                            count: None,
                        }],
                    });
                let pulled_layout =
                    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some("intertrack pulled lines"),
                        bind_group_layouts: &[Some(&bind_group_layout), Some(&points_layout)],
                        immediate_size: 0,
                    });
                let module = line_module(LINE_PULLED_WGSL);
                let make = |n| make_n("intertrack lines (pulled)", &pulled_layout, &module, &[], n);
                let pipelines = (make(sample_count), (sample_count > 1).then(|| make(1)));
                let failed = pollster::block_on(scope.pop()).is_some();
                (!failed).then_some((pipelines, points_layout))
            })
            .flatten();
        // The 1x copy (for trail caches) only when the main pipeline has MSAA.
        let ((line_pipeline, line_pipeline_1x), line_path, points_layout) = match pulled {
            Some((pipelines, points_layout)) => (pipelines, LinePath::Pulled, Some(points_layout)),
            None => {
                let module = line_module(LINE_INSTANCED_WGSL);
                let make = |n| make_n("intertrack lines", &layout, &module, &line_buffers, n);
                let pipelines = (make(sample_count), (sample_count > 1).then(|| make(1)));
                (pipelines, LinePath::Instanced, None)
            }
        };
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("intertrack trail cache"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let composite_pipeline = {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("composite.wgsl"),
                source: wgpu::ShaderSource::Wgsl(COMPOSITE_WGSL.into()),
            });
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("intertrack trail cache"),
                bind_group_layouts: &[Some(&composite_layout)],
                immediate_size: 0,
            });
            let premultiplied = [Some(wgpu::ColorTargetState {
                format: target_format,
                blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::ALL,
            })];
            make_with(
                "intertrack trail cache composite",
                &layout,
                &module,
                &[],
                sample_count,
                &premultiplied,
            )
        };
        let fill_pipeline = make("intertrack fills", &layout, &fill_module, &fill_buffers);

        Renderer {
            target_format,
            sample_count,
            line_pipeline,
            line_path,
            points_layout,
            points_bind_groups: HashMap::new(),
            frames_encoded: 0,
            line_pipeline_1x,
            composite_pipeline,
            composite_layout,
            caches: (0..3).map(|_| TrailCache::default()).collect(),
            cache_enabled: true,
            background: Background::default(),
            finest_scale: None,
            generation: 0,
            fill_pipeline,
            uniform_buffer,
            uniform_bind_group,
            msaa: None,
            statics: StaticBuffers::new(device),
            scratch: GrowBuffer::new(device, "intertrack scratch lines", 64 * 1024),
            scene: None,
            draws: Vec::new(),
            uniforms: Vec::new(),
            rects: Vec::new(),
            clear: wgpu::Color::WHITE,
            size_px: [1, 1],
            overlay: Overlay::new(device, target_format, sample_count),
            last_instances: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{
        COMPOSITE_WGSL, DRAW_WGSL, FILL_WGSL, LINE_INSTANCED_WGSL, LINE_PULLED_WGSL, LINE_WGSL,
    };

    /// lavapipe recompiles a shader whenever the value of a uniform that alone
    /// decides a branch changes (it inlines such uniforms), which made every
    /// frame cost a compilation (~18 ms with Mesa's disk cache, ~600 ms
    /// without). Branches on the per-draw uniform `draw` are therefore
    /// written with `select`; this keeps them out.
    #[test]
    pub(super) fn no_branch_reads_the_draw_uniform() {
        for (name, source) in [
            ("draw.wgsl", DRAW_WGSL),
            ("line.wgsl", LINE_WGSL),
            ("line_pulled.wgsl", LINE_PULLED_WGSL),
            ("line_instanced.wgsl", LINE_INSTANCED_WGSL),
            ("fill.wgsl", FILL_WGSL),
            ("composite.wgsl", COMPOSITE_WGSL),
        ] {
            for (n, line) in source.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                let branches = ["if ", "if(", "while ", "for ", "for(", "switch "]
                    .iter()
                    .any(|k| {
                        code.trim_start().starts_with(k) || code.contains(&format!("else {k}"))
                    });
                assert!(
                    !(branches && code.contains("draw.")),
                    "{name}:{}: a branch reads the `draw` uniform; use select(): {line}",
                    n + 1
                );
            }
        }
    }

    /// The same for egui's shader, which the app and the overlay run
    /// through the patched egui-wgpu in `vendor/egui-wgpu` (see its
    /// PATCH.md): with stock egui-wgpu the app ran 3x slower on lavapipe.
    #[test]
    pub(super) fn the_patched_egui_shader_branches_on_constants_only() {
        let egui = include_str!("../../../vendor/egui-wgpu/src/egui.wgsl");
        for (n, line) in egui.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            // r_tex_flags too: on lavapipe (Mesa 22.3) a fragment branch on
            // it recompiled the shader every frame and kept each copy, so a
            // sequence grew ~0.6 MB a frame and slowed down (issue 20, 7).
            assert!(
                !(code.contains("if ")
                    && (code.contains("r_locals.") || code.contains("r_tex_flags"))),
                "vendor/egui-wgpu/src/egui.wgsl:{}: a branch on a uniform: {line}",
                n + 1
            );
            assert!(
                !(code.contains("if ") && code.contains("wrap_mode")),
                "vendor/egui-wgpu/src/egui.wgsl:{}: a branch on r_tex_flags' wrap mode: {line}",
                n + 1
            );
        }
        assert!(egui.contains("override DITHERING: bool"));
    }
}
