//! The crate's single error type.

/// Everything that can go wrong while turning plot data into image bytes.
///
/// Rendering never panics on bad input; it returns one of these instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// A series, curve or grid that must contain data is empty.
    #[error("{what}: no data")]
    EmptyData {
        /// Which item is empty (e.g. `series "arm"`).
        what: String,
    },
    /// Two arrays that must have the same length do not.
    #[error("{what}: length mismatch (expected {expected}, found {found})")]
    LengthMismatch {
        /// Which item is inconsistent.
        what: String,
        /// The length that was expected (e.g. `x.len()`).
        expected: usize,
        /// The length that was found (e.g. `y.len()`).
        found: usize,
    },
    /// After skipping non-finite samples (and non-positive samples on
    /// logarithmic axes) nothing drawable remains.
    #[error("{what}: nothing to draw (no finite data points{log_note})")]
    NoDrawableData {
        /// Which plot or panel.
        what: String,
        /// Extra explanation, e.g. about logarithmic axes (may be empty).
        log_note: String,
    },
    /// An explicit axis range is unusable (reversed, empty, non-finite, or
    /// non-positive on a logarithmic axis).
    #[error("invalid range for {axis}: {reason}")]
    InvalidRange {
        /// Which axis.
        axis: String,
        /// Why it is invalid.
        reason: String,
    },
    /// Input data violates a structural requirement (e.g. heat-map
    /// coordinates not strictly increasing).
    #[error("invalid data for {what}: {reason}")]
    InvalidData {
        /// Which item.
        what: String,
        /// Why it is invalid.
        reason: String,
    },
    /// The requested image size is zero or unreasonably large.
    #[error("invalid image size {width}x{height}")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// The embedded font could not be registered with plotters.
    #[error("could not register the embedded DejaVu font")]
    Font,
    /// The plotters drawing backend reported an error.
    #[error("drawing backend failed: {0}")]
    Backend(String),
    /// Encoding the rendered bitmap as PNG failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
}
