//! Validation of albedo textures for the renderer (pure logic, no WebGL): RGBA8 images whose
//! rows run top to bottom, as `ImageData` gives them.
//!
//! UV convention: the template's UVs are glTF's (origin at the image's top-left corner, v
//! downwards). The rows are uploaded top row first with `UNPACK_FLIP_Y` off, so WebGL's texture
//! coordinate t = 0 is the image's top row and the shader samples `texture(u_albedo, uv)` with
//! no flip: UV (u, v) shows image pixel (u·width, v·height) counted from the top-left.

use std::fmt;

/// Why an RGBA image cannot be a texture.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TextureError {
    /// Width or height is zero.
    ZeroSize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// Larger than the GPU's `MAX_TEXTURE_SIZE` on a side.
    TooLarge {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// The GPU's limit.
        max: u32,
    },
    /// The byte count is not `4 × width × height`.
    WrongLength {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Bytes given.
        got: usize,
    },
}

impl fmt::Display for TextureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            TextureError::ZeroSize { width, height } => {
                write!(f, "texture size must be at least 1×1, got {width}×{height}")
            }
            TextureError::TooLarge { width, height, max } => {
                write!(f, "texture {width}×{height} is larger than this GPU's MAX_TEXTURE_SIZE {max}")
            }
            TextureError::WrongLength { width, height, got } => match rgba_len(width, height) {
                Some(want) => write!(f, "texture {width}×{height} needs {want} RGBA bytes, got {got}"),
                None => write!(f, "texture {width}×{height} is too large to address, got {got} bytes"),
            },
        }
    }
}

impl std::error::Error for TextureError {}

/// `4 × width × height`, when it fits a `usize`.
#[must_use]
pub fn rgba_len(width: u32, height: u32) -> Option<usize> {
    (width as usize).checked_mul(height as usize)?.checked_mul(4)
}

/// Checks an RGBA8 image against a GPU limit (`MAX_TEXTURE_SIZE`).
pub fn validate(width: u32, height: u32, len: usize, max_size: u32) -> Result<(), TextureError> {
    if width == 0 || height == 0 {
        return Err(TextureError::ZeroSize { width, height });
    }
    if width > max_size || height > max_size {
        return Err(TextureError::TooLarge { width, height, max: max_size });
    }
    if rgba_len(width, height) != Some(len) {
        return Err(TextureError::WrongLength { width, height, got: len });
    }
    Ok(())
}

/// Number of mipmap levels of a full chain down to 1×1.
#[must_use]
pub fn mip_levels(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::core_test!(accepts_matching_sizes, {
        assert_eq!(validate(1, 1, 4, 4096), Ok(()));
        assert_eq!(validate(512, 256, 512 * 256 * 4, 4096), Ok(()));
        assert_eq!(validate(4096, 4096, 4096 * 4096 * 4, 4096), Ok(()));
    });

    crate::core_test!(refuses_zero_sizes, {
        assert_eq!(validate(0, 4, 0, 4096), Err(TextureError::ZeroSize { width: 0, height: 4 }));
        assert_eq!(validate(4, 0, 0, 4096), Err(TextureError::ZeroSize { width: 4, height: 0 }));
        assert!(validate(0, 0, 0, 4096).unwrap_err().to_string().contains("at least 1×1"));
    });

    crate::core_test!(refuses_sizes_over_the_limit, {
        let e = validate(4097, 1, 4097 * 4, 4096).unwrap_err();
        assert_eq!(e, TextureError::TooLarge { width: 4097, height: 1, max: 4096 });
        assert!(e.to_string().contains("MAX_TEXTURE_SIZE 4096"));
        assert!(validate(1, 4097, 4097 * 4, 4096).is_err());
    });

    crate::core_test!(refuses_wrong_lengths, {
        let e = validate(2, 2, 15, 4096).unwrap_err();
        assert_eq!(e, TextureError::WrongLength { width: 2, height: 2, got: 15 });
        assert_eq!(e.to_string(), "texture 2×2 needs 16 RGBA bytes, got 15");
        assert!(validate(2, 2, 17, 4096).is_err());
        // RGB instead of RGBA
        assert!(validate(4, 4, 48, 4096).is_err());
        // sizes whose byte count does not fit in usize cannot match any buffer
        assert!(validate(u32::MAX, u32::MAX, 0, u32::MAX).is_err());
    });

    crate::core_test!(counts_mip_levels, {
        assert_eq!(mip_levels(1, 1), 1);
        assert_eq!(mip_levels(2, 1), 2);
        assert_eq!(mip_levels(512, 512), 10);
        assert_eq!(mip_levels(513, 100), 10);
        assert_eq!(mip_levels(1024, 512), 11);
    });
}
