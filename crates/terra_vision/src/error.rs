//! The crate's error type.

/// What went wrong in a `terra_vision` call; each variant says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum VisionError {
    /// The pixel buffer does not hold `width * height` pixels.
    #[error("image of {width}x{height} pixels needs {expected} pixels of data, got {actual}")]
    SizeMismatch {
        /// Image width, pixels.
        width: usize,
        /// Image height, pixels.
        height: usize,
        /// `width * height`.
        expected: usize,
        /// Pixels actually supplied.
        actual: usize,
    },
    /// An image with no rows or no columns.
    #[error("image is empty ({width}x{height}); supply at least one pixel")]
    EmptyImage {
        /// Image width, pixels.
        width: usize,
        /// Image height, pixels.
        height: usize,
    },
    /// Two images of one frame (e.g. range and color) differ in size.
    #[error(
        "{what}: {width_a}x{height_a} and {width_b}x{height_b} pixels differ; use images of one frame"
    )]
    FrameSizeMismatch {
        /// Which images were compared.
        what: &'static str,
        /// First width, pixels.
        width_a: usize,
        /// First height, pixels.
        height_a: usize,
        /// Second width, pixels.
        width_b: usize,
        /// Second height, pixels.
        height_b: usize,
    },
    /// Geometry features need at least [`crate::geometry::MIN_POINTS_FOR_GEOMETRY`] points.
    #[error("geometry features need at least {min} points, got {count}")]
    TooFewPoints {
        /// Points supplied.
        count: usize,
        /// Minimum needed.
        min: usize,
    },
    /// A point with a NaN or infinite coordinate was passed to the geometry features.
    #[error("point {index} has a non-finite coordinate; drop invalid range points first")]
    NonFinitePoint {
        /// Index of the first bad point.
        index: usize,
    },
    /// A sample of an input image is NaN or infinite (e.g. an RGB channel).
    #[error("{what}: sample at pixel {index} is not finite; supply finite values")]
    NonFiniteSample {
        /// Which input.
        what: &'static str,
        /// Row-major index of the first bad pixel.
        index: usize,
    },
    /// An option outside its documented range.
    #[error("option {name} = {value} is invalid: {expected}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// The offending value, printed.
        value: String,
        /// What is allowed.
        expected: &'static str,
    },
}

/// `Result` with [`VisionError`] as the default error.
pub type Result<T, E = VisionError> = std::result::Result<T, E>;
