//! A minimal row-major image with the channel count in its type (kornia style).

use crate::error::{Result, VisionError};

/// A row-major `height x width` image of `C` f32 channels per pixel.
///
/// Pixel `(row, col)` is `data[row * width + col]`. The channel count is part
/// of the type, so an RGB image ([`RgbImage`]) cannot be passed where color
/// features ([`ColorImage`]) are expected.
///
/// ```
/// # use terra_vision::Image;
/// let img = Image::<3>::new(2, 1, vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])?;
/// assert_eq!(img.pixel(0, 1), [0.0, 1.0, 0.0]);
/// # Ok::<(), terra_vision::VisionError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Image<const C: usize> {
    width: usize,
    height: usize,
    data: Vec<[f32; C]>,
}

/// RGB image, each channel in `[0, 1]`.
pub type RgbImage = Image<3>;
/// Per-pixel color features `[sin(hue), cos(hue), saturation, value]` (3.1.2.1.1).
pub type ColorImage = Image<4>;
/// Per-pixel texture features `[fh3, fd3, fv3, fh2, fd2, fv2, fh1, fd1, fv1]` (eqs. 3-13 to 3-21).
pub type TextureImage = Image<9>;

impl<const C: usize> Image<C> {
    /// An image from row-major pixel data.
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`] if either side is zero,
    /// [`VisionError::SizeMismatch`] if `data.len() != width * height`.
    pub fn new(width: usize, height: usize, data: Vec<[f32; C]>) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(VisionError::EmptyImage { width, height });
        }
        let expected = width * height;
        if data.len() != expected {
            return Err(VisionError::SizeMismatch {
                width,
                height,
                expected,
                actual: data.len(),
            });
        }
        Ok(Image {
            width,
            height,
            data,
        })
    }

    /// An image whose pixel `(row, col)` is `f(row, col)`.
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`] if either side is zero.
    pub fn from_fn(
        width: usize,
        height: usize,
        mut f: impl FnMut(usize, usize) -> [f32; C],
    ) -> Result<Self> {
        let mut data = Vec::with_capacity(width * height);
        for row in 0..height {
            for col in 0..width {
                data.push(f(row, col));
            }
        }
        Self::new(width, height, data)
    }

    /// Width, pixels (columns).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height, pixels (rows).
    pub fn height(&self) -> usize {
        self.height
    }

    /// Row-major pixels.
    pub fn data(&self) -> &[[f32; C]] {
        &self.data
    }

    /// The pixel at `(row, col)`.
    ///
    /// # Panics
    /// If `row >= height` or `col >= width`.
    pub fn pixel(&self, row: usize, col: usize) -> [f32; C] {
        assert!(row < self.height && col < self.width, "pixel out of bounds");
        self.data[row * self.width + col]
    }

    /// The pixels as one flat `height x width x C` slice (for `.npy` export).
    pub fn as_flat(&self) -> impl Iterator<Item = f32> + '_ {
        self.data.iter().flat_map(|p| p.iter().copied())
    }

    /// Consume the image, returning its row-major pixels.
    pub fn into_data(self) -> Vec<[f32; C]> {
        self.data
    }
}

impl Image<3> {
    /// An RGB image from interleaved 8-bit samples (`[r, g, b, r, g, b, ...]`), scaled to `[0, 1]`.
    ///
    /// # Errors
    /// As [`Image::new`], with sizes in pixels (`bytes.len() / 3`).
    pub fn from_rgb8(width: usize, height: usize, bytes: &[u8]) -> Result<Self> {
        if !bytes.len().is_multiple_of(3) {
            return Err(VisionError::SizeMismatch {
                width,
                height,
                expected: width * height,
                actual: bytes.len() / 3,
            });
        }
        let data = bytes
            .chunks_exact(3)
            .map(|p| {
                [
                    f32::from(p[0]) / 255.0,
                    f32::from(p[1]) / 255.0,
                    f32::from(p[2]) / 255.0,
                ]
            })
            .collect();
        Self::new(width, height, data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_errors() {
        assert!(matches!(
            Image::<3>::new(2, 2, vec![[0.0; 3]; 3]),
            Err(VisionError::SizeMismatch { .. })
        ));
        assert!(matches!(
            Image::<1>::new(0, 2, vec![]),
            Err(VisionError::EmptyImage { .. })
        ));
        assert!(Image::<3>::from_rgb8(1, 1, &[1, 2]).is_err());
    }

    #[test]
    fn rgb8_scaling() -> Result<()> {
        let img = Image::<3>::from_rgb8(1, 1, &[255, 0, 51])?;
        assert_eq!(img.pixel(0, 0), [1.0, 0.0, 0.2]);
        Ok(())
    }
}
