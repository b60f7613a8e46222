//! Colours: light and dark themes built on the Okabe–Ito colour-blind-safe palette.

use super::scene::Mode;

/// A linear-light-agnostic RGBA colour with components in `0..=1`, in sRGB encoding.
///
/// The renderer converts to linear light where the target format needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgba(pub [f32; 4]);

impl Rgba {
    /// Opaque colour from 8-bit sRGB components.
    pub const fn rgb8(r: u8, g: u8, b: u8) -> Self {
        Rgba([r as f32 / 255.0, g as f32 / 255.0, b as f32 / 255.0, 1.0])
    }

    /// Same colour with alpha `a`.
    pub const fn with_alpha(self, a: f32) -> Self {
        Rgba([self.0[0], self.0[1], self.0[2], a])
    }

    /// Opaque mix `self·(1-k) + other·k` in sRGB space (used for "faint" colours).
    pub fn mix(self, other: Rgba, k: f32) -> Self {
        let m = |a: f32, b: f32| a + (b - a) * k;
        Rgba([
            m(self.0[0], other.0[0]),
            m(self.0[1], other.0[1]),
            m(self.0[2], other.0[2]),
            m(self.0[3], other.0[3]),
        ])
    }

    /// Components in linear light (alpha untouched).
    pub fn to_linear(self) -> [f32; 4] {
        let f = |c: f32| {
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        [f(self.0[0]), f(self.0[1]), f(self.0[2]), self.0[3]]
    }

    /// 8-bit sRGB components with unmultiplied alpha.
    pub fn to_rgba8(self) -> [u8; 4] {
        let q = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
        [q(self.0[0]), q(self.0[1]), q(self.0[2]), q(self.0[3])]
    }
}

/// Okabe–Ito palette (Okabe & Ito 2008), safe for the common colour-vision deficiencies.
pub mod okabe_ito {
    use super::Rgba;
    /// Orange.
    pub const ORANGE: Rgba = Rgba::rgb8(0xE6, 0x9F, 0x00);
    /// Sky blue.
    pub const SKY_BLUE: Rgba = Rgba::rgb8(0x56, 0xB4, 0xE9);
    /// Bluish green.
    pub const BLUISH_GREEN: Rgba = Rgba::rgb8(0x00, 0x9E, 0x73);
    /// Yellow.
    pub const YELLOW: Rgba = Rgba::rgb8(0xF0, 0xE4, 0x42);
    /// Blue.
    pub const BLUE: Rgba = Rgba::rgb8(0x00, 0x72, 0xB2);
    /// Vermillion.
    pub const VERMILLION: Rgba = Rgba::rgb8(0xD5, 0x5E, 0x00);
    /// Reddish purple.
    pub const REDDISH_PURPLE: Rgba = Rgba::rgb8(0xCC, 0x79, 0xA7);
}

/// All colours used by one theme.
#[derive(Clone, Debug, PartialEq)]
pub struct Theme {
    /// Whether this is a dark theme (affects egui text rendering).
    pub dark: bool,
    /// Background clear colour.
    pub background: Rgba,
    /// Minor grid lines.
    pub grid_minor: Rgba,
    /// Major grid lines.
    pub grid_major: Rgba,
    /// Coordinate axes through the origin.
    pub axis: Rgba,
    /// Text, tick labels, legend.
    pub text: Rgba,
    /// Legend / text panel background.
    pub panel: Rgba,
    /// Whole reference path (faint).
    pub reference: Rgba,
    /// Predicted path (faint).
    pub predicted: Rgba,
    /// Trail of the reference point P.
    pub p_trail: Rgba,
    /// Reference point P marker.
    pub p_marker: Rgba,
    /// Trail of the axle midpoint M.
    pub m_trail: Rgba,
    /// Robot chassis fill.
    pub chassis_fill: Rgba,
    /// Robot chassis outline, wheels, link M→N.
    pub chassis_line: Rgba,
    /// Colour of N's trail (and phase trail) per [`Mode`], indexed by [`Mode::index`].
    pub modes: [Rgba; 4],
    /// Ωρ outline when N is inside.
    pub set_inside: Rgba,
    /// Ωρ outline when N is outside.
    pub set_outside: Rgba,
    /// Opacity of the Ωρ fill (blending is in linear light on sRGB targets).
    pub set_fill_alpha: f32,
}

impl Theme {
    /// Light theme (white paper background), suitable for figures.
    pub fn light() -> Self {
        use okabe_ito::*;
        let bg = Rgba::rgb8(0xFF, 0xFF, 0xFF);
        let ink = Rgba::rgb8(0x1A, 0x1A, 0x1A);
        Theme {
            dark: false,
            background: bg,
            grid_minor: ink.mix(bg, 0.95),
            grid_major: ink.mix(bg, 0.87),
            axis: ink.mix(bg, 0.6),
            text: ink,
            panel: Rgba::rgb8(0xFF, 0xFF, 0xFF).with_alpha(0.88),
            reference: ink.mix(bg, 0.78),
            predicted: ink.mix(bg, 0.45),
            p_trail: ink.mix(bg, 0.25),
            p_marker: ink,
            m_trail: ink.mix(bg, 0.55),
            chassis_fill: Rgba::rgb8(0xDD, 0xDD, 0xDD),
            chassis_line: ink,
            modes: [BLUISH_GREEN, BLUE, VERMILLION, REDDISH_PURPLE],
            set_inside: BLUISH_GREEN,
            set_outside: VERMILLION,
            set_fill_alpha: 0.10,
        }
    }

    /// Dark theme (for the interactive window).
    pub fn dark() -> Self {
        use okabe_ito::*;
        let bg = Rgba::rgb8(0x16, 0x18, 0x1C);
        let ink = Rgba::rgb8(0xEE, 0xEE, 0xEE);
        Theme {
            dark: true,
            background: bg,
            grid_minor: ink.mix(bg, 0.93),
            grid_major: ink.mix(bg, 0.84),
            axis: ink.mix(bg, 0.55),
            text: ink,
            panel: bg.with_alpha(0.85),
            reference: ink.mix(bg, 0.72),
            predicted: ink.mix(bg, 0.45),
            p_trail: ink.mix(bg, 0.45),
            p_marker: ink,
            m_trail: ink.mix(bg, 0.5),
            chassis_fill: Rgba::rgb8(0x44, 0x48, 0x50),
            chassis_line: ink,
            modes: [BLUISH_GREEN, SKY_BLUE, ORANGE, REDDISH_PURPLE],
            set_inside: BLUISH_GREEN,
            set_outside: ORANGE,
            set_fill_alpha: 0.04,
        }
    }

    /// Colour of the N trail for `mode`.
    pub fn mode(&self, mode: Mode) -> Rgba {
        self.modes[mode.index() as usize]
    }
}

impl Default for Theme {
    fn default() -> Self {
        Theme::light()
    }
}
