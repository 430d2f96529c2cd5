//! Conversions between the warp buffers and the `image` crate, and PNG
//! files (only with the `app` feature).

use std::path::Path;

use image::{ImageEncoder, RgbaImage};

use super::{Canvas, Texture, WarpError};

impl Texture {
    pub fn from_image(image: &RgbaImage) -> Result<Texture, WarpError> {
        Texture::from_rgba8(image.width(), image.height(), image.as_raw())
    }
}

impl Canvas {
    pub fn to_image(&self) -> RgbaImage {
        RgbaImage::from_raw(self.width, self.height, self.pixels.clone()).expect("a canvas holds its own size")
    }
}

/// Reads an image file (PNG) as a texture; any colour type is converted to
/// RGBA8.
pub fn load_texture(path: &Path) -> Result<Texture, WarpError> {
    let fail = |message: String| WarpError::Image { path: path.display().to_string(), message };
    let reader = image::ImageReader::open(path).map_err(|e| fail(e.to_string()))?;
    let reader = reader.with_guessed_format().map_err(|e| fail(e.to_string()))?;
    let decoded = reader.decode().map_err(|e| fail(format!("cannot decode the image: {e}")))?;
    Texture::from_image(&decoded.to_rgba8()).map_err(|e| fail(e.to_string()))
}

/// The canvas as PNG bytes (RGBA8; the same canvas always gives the same
/// bytes).
pub fn encode_png(canvas: &Canvas) -> Result<Vec<u8>, WarpError> {
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(&canvas.pixels, canvas.width, canvas.height, image::ExtendedColorType::Rgba8)
        .map_err(|e| WarpError::Image { path: "PNG output".into(), message: e.to_string() })?;
    Ok(bytes)
}
