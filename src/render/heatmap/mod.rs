//! Heatmaps of one or two swept parameters (the atlas's picture), drawn by
//! the same code into a PNG and into the app's panel.
//!
//! Like the rest of `render` it knows nothing of the simulation: callers fill
//! a [`HeatmapInput`] (axes, one value or status per cell, a colour scale,
//! a marker, curves in axis units). [`HeatmapRenderer`] is the long-lived
//! renderer (`prepare` then `render` into any texture view, as
//! [`Renderer`](super::Renderer)); [`render_heatmap`] draws one offscreen and
//! reads it back; [`heatmap_cell_at`] and [`heatmap_point_at`] answer what is
//! under a pixel with the layout the drawing uses.
//!
//! # How it draws
//! Everything is one egui pass rendered by egui-wgpu (the scene overlay's
//! machinery, `Overlay::paint`): the cells are one mesh
//! with a flat colour per cell quad (viridis, [`colormap::viridis`]), curves
//! and the marker are egui's feathered strokes (anti-aliased; dashes
//! with `Shape::dashed_line`) as a light line on a dark halo so they show on
//! every colour of the map, text is egui's. Cells span the midpoints between
//! their centres in the axis's own scale (geometric midpoints on log axes),
//! so every cell of an axis is equally wide.

pub mod colormap;
mod layout;
mod paint;
pub mod ticks;

pub use layout::{heatmap_cell_at, heatmap_point_at};

use super::offscreen::{Headless, OffscreenTarget, RgbaImage, OFFSCREEN_FORMAT};
use super::overlay::Overlay;
use super::theme::{Rgba, Theme};
use super::RenderError;

/// Everything a heatmap shows.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatmapInput {
    /// Title above the plot, e.g. "settling time — paper.toml, θ0 = 2".
    pub title: String,
    /// The horizontal axis.
    pub x: HeatAxis,
    /// The vertical axis; `None`: a one-axis sweep, drawn as a single strip
    /// whose vertical coordinate runs from 0 (bottom) to 1 (top).
    pub y: Option<HeatAxis>,
    /// `nx · ny` cells, y outer and x inner; row 0 is the lowest y value
    /// (drawn at the bottom).
    pub values: Vec<HeatValue>,
    /// How values map to colours.
    pub scale: ColorScale,
    /// Legend entries for cells that carry no value ([`HeatValue::Status`]).
    pub statuses: Vec<StatusStyle>,
    /// The base scenario's point (axis units), drawn as a crosshair.
    pub marker: Option<[f64; 2]>,
    /// Curves in axis units (Theorem 1's boundaries).
    pub curves: Vec<HeatCurve>,
}

/// One axis of a sweep: `n` cell centres from `lo` to `hi`.
///
/// Cell `i`'s centre is `lo + (hi − lo)·i/(n − 1)`, or `lo·(hi/lo)^(i/(n − 1))`
/// when `log`; a cell spans the midpoints to its neighbours in the axis's own
/// scale (geometric midpoints on log axes), the end cells symmetric.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatAxis {
    /// Name and unit, e.g. "period T \[s\]".
    pub label: String,
    /// First cell centre.
    pub lo: f64,
    /// Last cell centre.
    pub hi: f64,
    /// Number of cells (at least 1; `lo < hi` when 2 or more).
    pub n: usize,
    /// Logarithmic spacing (`lo > 0`).
    pub log: bool,
}

/// What one cell shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HeatValue {
    /// A value, coloured by the [`ColorScale`] (clamped to its range).
    Value(f64),
    /// No value (e.g. the settling time of a cell that did not settle):
    /// hatched grey, named "undefined" in the legend.
    Undefined,
    /// A status without a value: index into [`HeatmapInput::statuses`].
    Status(usize),
}

/// The colour scale: viridis from `lo` (dark) to `hi` (bright).
#[derive(Clone, Debug, PartialEq)]
pub struct ColorScale {
    /// Name and unit, e.g. "settling time \[s\]".
    pub label: String,
    /// Value at the dark end.
    pub lo: f64,
    /// Value at the bright end.
    pub hi: f64,
    /// Logarithmic scale (ticks at decades, and 2 and 5 where they fit).
    pub log: bool,
}

/// How cells of one status are drawn and named.
#[derive(Clone, Debug, PartialEq)]
pub struct StatusStyle {
    /// Legend name: "outside", "failed", "invalid", "not settled", …
    pub name: String,
    /// Flat fill colour.
    pub color: Rgba,
}

/// A curve over the heatmap, in axis units.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatCurve {
    /// Points; a NaN point splits the curve into pieces.
    pub points: Vec<[f64; 2]>,
    /// Dashed (else solid).
    pub dashed: bool,
    /// Legend label.
    pub label: String,
}

impl HeatmapInput {
    /// Checks the shape of the input: axes with `n ≥ 1`, finite bounds,
    /// `lo < hi` when `n ≥ 2`, `lo > 0` on log axes, `nx · ny` values and
    /// status indices inside `statuses`.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |s: String| Err(RenderError::BadInput(s));
        for (name, axis) in std::iter::once(("x", &self.x)).chain(self.y.iter().map(|a| ("y", a))) {
            if axis.n == 0 {
                return bad(format!("heatmap {name} axis has no cells"));
            }
            if !axis.lo.is_finite() || !axis.hi.is_finite() {
                return bad(format!("heatmap {name} axis bounds must be finite"));
            }
            if axis.n >= 2 && axis.lo >= axis.hi {
                return bad(format!("heatmap {name} axis needs lo < hi"));
            }
            if axis.log && axis.lo <= 0.0 {
                return bad(format!(
                    "heatmap {name} axis is logarithmic and needs lo > 0"
                ));
            }
        }
        let cells = self.x.n * self.y.as_ref().map_or(1, |a| a.n);
        if self.values.len() != cells {
            return bad(format!(
                "heatmap has {} values for {cells} cells",
                self.values.len()
            ));
        }
        if let Some(s) = self.values.iter().find_map(|v| match v {
            HeatValue::Status(s) if *s >= self.statuses.len() => Some(*s),
            _ => None,
        }) {
            return bad(format!(
                "heatmap status {s} has no style ({} given)",
                self.statuses.len()
            ));
        }
        Ok(())
    }
}

/// Draws heatmaps into any colour target (a window's texture or the
/// offscreen one): [`HeatmapRenderer::prepare`] then [`HeatmapRenderer::render`].
pub struct HeatmapRenderer {
    target_format: wgpu::TextureFormat,
    overlay: Overlay,
    clear: wgpu::Color,
}

impl HeatmapRenderer {
    /// A renderer for targets of `target_format` (no MSAA: egui feathers
    /// its edges and the cells are axis-aligned).
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Self {
        HeatmapRenderer {
            target_format,
            overlay: Overlay::new(device, target_format, 1),
            clear: wgpu::Color::WHITE,
        }
    }

    /// Colour format this renderer draws into.
    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.target_format
    }

    /// Lays out and tessellates `input` for a `size_px` target at
    /// `pixels_per_point` (layout and hit tests work in points: pass
    /// `size_px / pixels_per_point` to [`heatmap_cell_at`]).
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        input: &HeatmapInput,
        size_px: [u32; 2],
        pixels_per_point: f32,
        dark: bool,
    ) -> Result<(), RenderError> {
        input.validate()?;
        let theme = if dark { Theme::dark() } else { Theme::light() };
        let bg = if self.target_format.is_srgb() {
            theme.background.to_linear()
        } else {
            theme.background.0
        };
        self.clear = wgpu::Color {
            r: f64::from(bg[0]),
            g: f64::from(bg[1]),
            b: f64::from(bg[2]),
            a: 1.0,
        };
        let size_px = [size_px[0].max(1), size_px[1].max(1)];
        self.overlay
            .paint(device, queue, size_px, pixels_per_point, |painter, ppp| {
                let size_pt = [size_px[0] as f32 / ppp, size_px[1] as f32 / ppp];
                let l = layout::layout(input, size_pt);
                paint::paint(painter, input, &l, &theme);
            });
        Ok(())
    }

    /// Records the prepared heatmap into `encoder`, drawing into `target`
    /// (a view of a texture of the size given to `prepare`). Submit the
    /// returned buffers before `encoder`, then call
    /// [`HeatmapRenderer::finish_frame`].
    pub fn encode(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
    ) -> Vec<wgpu::CommandBuffer> {
        let extra = self.overlay.update_buffers(device, queue, encoder);
        let mut pass = crate::render::begin_pass(
            encoder,
            "intertrack heatmap",
            target,
            None,
            wgpu::LoadOp::Clear(self.clear),
        );
        self.overlay.render(&mut pass);
        drop(pass);
        extra
    }

    /// Records and submits the prepared heatmap, drawing into `target`.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
    ) {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("intertrack heatmap"),
        });
        let extra = self.encode(device, queue, &mut encoder, target);
        queue.submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
        self.finish_frame();
    }

    /// Frees egui textures released by the last frame (`render` calls it).
    pub fn finish_frame(&mut self) {
        self.overlay.free_textures();
    }
}

/// Draws `input` offscreen at `size` pixels (1 px per point; light theme
/// unless `dark`) and reads it back. The bytes are deterministic for a given
/// adapter.
pub fn render_heatmap(
    input: &HeatmapInput,
    size: [u32; 2],
    dark: bool,
) -> Result<RgbaImage, RenderError> {
    input.validate()?;
    let gpu = Headless::new()?;
    let (device, queue) = (&gpu.device, &gpu.queue);
    let target = OffscreenTarget::new(device, size[0], size[1])?;
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let mut renderer = HeatmapRenderer::new(device, OFFSCREEN_FORMAT);
    renderer.prepare(device, queue, input, size, 1.0, dark)?;
    renderer.render(device, queue, &target.view);
    let image = target.read_rgba8(device, queue);
    if let Some(error) = pollster::block_on(scope.pop()) {
        return Err(RenderError::Gpu(error.to_string()));
    }
    image
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(label: &str, lo: f64, hi: f64, n: usize, log: bool) -> HeatAxis {
        HeatAxis {
            label: label.into(),
            lo,
            hi,
            n,
            log,
        }
    }

    fn input(x: HeatAxis, y: Option<HeatAxis>) -> HeatmapInput {
        let n = x.n * y.as_ref().map_or(1, |a| a.n);
        HeatmapInput {
            title: "t".into(),
            x,
            y,
            values: (0..n).map(|i| HeatValue::Value(i as f64)).collect(),
            scale: ColorScale {
                label: "v".into(),
                lo: 0.0,
                hi: n as f64,
                log: false,
            },
            statuses: vec![],
            marker: Some([1.0, 0.5]),
            curves: vec![],
        }
    }

    const SIZE: [u32; 2] = [1000, 800];

    fn plot(input: &HeatmapInput) -> egui::Rect {
        layout::layout(input, [SIZE[0] as f32, SIZE[1] as f32]).plot
    }

    #[test]
    fn cell_centres_map_back_to_their_cells_and_values() {
        for (xlog, ylog) in [(false, false), (true, false), (false, true), (true, true)] {
            let inp = input(
                axis("x", 0.5, 8.0, 7, xlog),
                Some(axis("y", 0.01, 0.9, 5, ylog)),
            );
            let l = layout::layout(&inp, [SIZE[0] as f32, SIZE[1] as f32]);
            for iy in 0..5 {
                for ix in 0..7 {
                    let c = l.cell_rect(ix, iy).center();
                    assert_eq!(heatmap_cell_at(&inp, SIZE, [c.x, c.y]), Some((ix, iy)));
                    let q = heatmap_point_at(&inp, SIZE, [c.x, c.y]).expect("inside");
                    let centre = |a: &HeatAxis, i: usize| {
                        let f = i as f64 / (a.n - 1) as f64;
                        if a.log {
                            a.lo * (a.hi / a.lo).powf(f)
                        } else {
                            a.lo + (a.hi - a.lo) * f
                        }
                    };
                    let (ex, ey) = (centre(&inp.x, ix), centre(inp.y.as_ref().unwrap(), iy));
                    assert!(
                        (q[0] - ex).abs() < 1e-4 * ex.abs().max(1.0),
                        "{q:?} vs {ex}"
                    );
                    assert!(
                        (q[1] - ey).abs() < 1e-4 * ey.abs().max(1.0),
                        "{q:?} vs {ey}"
                    );
                }
            }
        }
    }

    #[test]
    fn row_zero_is_at_the_bottom_and_edges_are_midpoints() {
        let inp = input(
            axis("x", 1.0, 100.0, 3, true),
            Some(axis("y", 0.0, 2.0, 3, false)),
        );
        let p = plot(&inp);
        let near = |x: f32, y: f32| heatmap_cell_at(&inp, SIZE, [x, y]);
        assert_eq!(near(p.left() + 1.0, p.bottom() - 1.0), Some((0, 0)));
        assert_eq!(near(p.right() - 1.0, p.top() + 1.0), Some((2, 2)));
        assert_eq!(near(p.left() - 1.0, p.center().y), None);
        assert_eq!(near(p.center().x, p.bottom() + 1.0), None);
        // Log x: centres 1, 10, 100; the edge between cells 0 and 1 is the
        // geometric midpoint √10, and the plot spans 10^-0.5 .. 10^2.5.
        let edge = heatmap_point_at(&inp, SIZE, [p.left() + p.width() / 3.0, p.center().y])
            .expect("inside");
        assert!((edge[0] - 10f64.sqrt()).abs() < 1e-3, "{edge:?}");
        let left = heatmap_point_at(&inp, SIZE, [p.left(), p.center().y]).expect("inside");
        assert!((left[0] - 10f64.powf(-0.5)).abs() < 1e-4, "{left:?}");
        // Linear y: centres 0, 1, 2; edges at -0.5, 0.5, 1.5, 2.5.
        let bottom = heatmap_point_at(&inp, SIZE, [p.center().x, p.bottom()]).expect("inside");
        assert!((bottom[1] + 0.5).abs() < 1e-4, "{bottom:?}");
    }

    #[test]
    fn a_strip_has_one_row_and_a_unit_y() {
        let inp = input(axis("x", 0.0, 1.0, 4, false), None);
        let p = plot(&inp);
        let c = p.center();
        assert_eq!(
            heatmap_cell_at(&inp, SIZE, [p.left() + 1.0, c.y]),
            Some((0, 0))
        );
        let q = heatmap_point_at(&inp, SIZE, [c.x, p.top()]).expect("inside");
        assert!(
            (q[1] - 1.0).abs() < 1e-6 && (q[0] - 0.5).abs() < 1e-6,
            "{q:?}"
        );
    }

    #[test]
    fn validation_names_the_problem() {
        let mut inp = input(axis("x", 0.0, 1.0, 4, false), None);
        assert!(inp.validate().is_ok());
        inp.values.pop();
        assert!(
            matches!(inp.validate(), Err(RenderError::BadInput(m)) if m.contains("3 values for 4"))
        );
        let mut inp = input(axis("x", 0.0, 1.0, 4, true), None);
        assert!(inp.validate().is_err());
        inp.x.log = false;
        inp.values[0] = HeatValue::Status(0);
        assert!(matches!(inp.validate(), Err(RenderError::BadInput(m)) if m.contains("status 0")));
    }
}
