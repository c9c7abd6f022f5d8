//! Colours, the default palette, colour maps for heat maps, and the colour helpers of the
//! drawing layer (brightness, a darker shade for text).

use plotters::style::RGBAColor;

/// An opaque sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Color {
    /// Red channel.
    pub r: u8,
    /// Green channel.
    pub g: u8,
    /// Blue channel.
    pub b: u8,
}

impl Color {
    /// A colour from its red, green and blue channels.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Self { r, g, b }
    }

    /// A colour from a `0xRRGGBB` literal.
    pub const fn hex(v: u32) -> Self {
        Self::rgb((v >> 16) as u8, (v >> 8) as u8, v as u8)
    }

    /// Black.
    pub const BLACK: Color = Color::rgb(0, 0, 0);
    /// Mid grey, used for reference lines.
    pub const GREY: Color = Color::rgb(110, 110, 110);
    /// The red used for critical points and warnings.
    pub const RED: Color = Color::hex(0xC0392B);

    pub(crate) fn rgba(self, alpha: f64) -> RGBAColor {
        RGBAColor(self.r, self.g, self.b, alpha)
    }

    fn lerp(a: Color, b: Color, t: f64) -> Color {
        let f = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
        Color::rgb(f(a.r, b.r), f(a.g, b.g), f(a.b, b.b))
    }

    /// Perceived brightness, 0–255.
    pub(crate) fn luma(self) -> f64 {
        0.299 * self.r as f64 + 0.587 * self.g as f64 + 0.114 * self.b as f64
    }

    /// A darker shade for text drawn in a line's colour.
    pub(crate) fn darker(self) -> Color {
        let f = |c: u8| (c as f64 * 0.75) as u8;
        Color::rgb(f(self.r), f(self.g), f(self.b))
    }
}

/// Default series palette: the Okabe–Ito colour-blind-safe colours in an
/// order that also stays distinguishable in greyscale print (the pale
/// yellow is left out), followed by black and brown.
pub const PALETTE: [Color; 8] = [
    Color::hex(0x0072B2), // blue
    Color::hex(0xD55E00), // vermilion
    Color::hex(0x009E73), // bluish green
    Color::hex(0xCC79A7), // reddish purple
    Color::hex(0xE69F00), // orange
    Color::hex(0x56B4E9), // sky blue
    Color::hex(0x000000), // black
    Color::hex(0x8C564B), // brown
];

/// The palette colour for the `i`-th series (cycling).
pub(crate) fn palette(i: usize) -> Color {
    PALETTE[i % PALETTE.len()]
}

/// Colour maps for [`Heatmap`](crate::Heatmap).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum ColorMap {
    /// Perceptually uniform dark-blue → green → yellow (matplotlib's
    /// viridis); readable in greyscale.
    #[default]
    Viridis,
    /// Perceptually uniform black → red → pale yellow (matplotlib's inferno).
    Inferno,
    /// Diverging blue → white → red, for signed quantities centred on the
    /// middle of the colour range.
    BlueRed,
    /// White → black.
    Greys,
}

const VIRIDIS: [u32; 9] = [
    0x440154, 0x472D7B, 0x3B528B, 0x2C728E, 0x21918C, 0x28AE80, 0x5EC962, 0xADDC30, 0xFDE725,
];
const INFERNO: [u32; 9] = [
    0x000004, 0x1F0C48, 0x550F6D, 0x88226A, 0xBA3655, 0xE35933, 0xF98C0A, 0xF9C932, 0xFCFFA4,
];
const BLUE_RED: [u32; 7] = [
    0x2166AC, 0x67A9CF, 0xD1E5F0, 0xF7F7F7, 0xFDDBC7, 0xEF8A62, 0xB2182B,
];

impl ColorMap {
    /// The colour at position `t` in `[0, 1]` (clamped; NaN maps to 0).
    pub fn at(self, t: f64) -> Color {
        let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
        let stops: &[u32] = match self {
            ColorMap::Viridis => &VIRIDIS,
            ColorMap::Inferno => &INFERNO,
            ColorMap::BlueRed => &BLUE_RED,
            ColorMap::Greys => &[0xFFFFFF, 0x000000],
        };
        let n = stops.len() - 1;
        let pos = t * n as f64;
        let i = (pos.floor() as usize).min(n - 1);
        Color::lerp(
            Color::hex(stops[i]),
            Color::hex(stops[i + 1]),
            pos - i as f64,
        )
    }

    /// A colour for NaN cells that stands out from every value of this map.
    pub(crate) fn nan_color(self) -> Color {
        match self {
            ColorMap::Viridis | ColorMap::Inferno => Color::hex(0xBDBDBD),
            ColorMap::BlueRed => Color::hex(0x4D4D4D),
            ColorMap::Greys => Color::hex(0xE7298A),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colormap_ends() {
        assert_eq!(ColorMap::Viridis.at(0.0), Color::hex(0x440154));
        assert_eq!(ColorMap::Viridis.at(1.0), Color::hex(0xFDE725));
        assert_eq!(ColorMap::Viridis.at(2.0), Color::hex(0xFDE725));
        assert_eq!(ColorMap::Greys.at(0.5), Color::rgb(128, 128, 128));
    }
}
