//! Pixel geometry: rectangles, the map from axis space to device pixels, and the plot area
//! with its two maps that laying out a panel produces.

use crate::axis::Scale;

/// A pixel rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Self { x0, y0, x1, y1 }
    }
    pub fn w(&self) -> f64 {
        self.x1 - self.x0
    }
    pub fn h(&self) -> f64 {
        self.y1 - self.y0
    }
    pub fn contains(&self, p: (f64, f64)) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
    pub fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    pub fn inside(&self, outer: &Rect) -> bool {
        self.x0 >= outer.x0 && self.x1 <= outer.x1 && self.y0 >= outer.y0 && self.y1 <= outer.y1
    }
}

/// Linear map from axis space to device pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Map {
    pub scale: Scale,
    pub lo: f64,
    pub hi: f64,
    pub p0: f64,
    pub p1: f64,
}

impl Map {
    pub fn px(&self, t: f64) -> f64 {
        self.p0 + (t - self.lo) / (self.hi - self.lo) * (self.p1 - self.p0)
    }
    /// Data value → pixel, `None` if not representable on this scale.
    pub fn data_px(&self, v: f64) -> Option<f64> {
        self.scale.fwd(v).map(|t| self.px(t))
    }
    pub fn contains_t(&self, t: f64) -> bool {
        let eps = 1e-9 * (self.hi - self.lo);
        t >= self.lo - eps && t <= self.hi + eps
    }
}

/// Result of laying out a panel.
#[derive(Debug, Clone)]
pub(crate) struct Geom {
    pub plot: Rect,
    pub x: Map,
    pub y: Map,
}
