//! OpenEXR float images (the format pbrt, Mitsuba and Blender write and compositors
//! read), through the image crate's OpenEXR codec: RGB, 32-bit float channels,
//! losslessly compressed, so a file holds the render's values bit for bit.

use std::io::{self, Cursor, Write};
use std::path::Path;

use crate::image_io::{Image, ImageError};
use crate::scene::MAX_IMAGE_SIDE;

/// The four bytes every OpenEXR file starts with.
const MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

pub fn is_exr(start: &[u8]) -> bool {
    start.starts_with(&MAGIC)
}

/// The OpenEXR bytes of `img`.
pub fn encode(img: &Image, w: &mut dyn Write) -> Result<(), image::ImageError> {
    use image::ImageEncoder;
    // The encoder seeks back to write its offset table, which a plain writer cannot.
    let mut buf = Cursor::new(Vec::new());
    image::codecs::openexr::OpenExrEncoder::new(&mut buf).write_image(
        bytemuck::cast_slice(&img.pixels),
        img.width,
        img.height,
        image::ExtendedColorType::Rgb32F,
    )?;
    w.write_all(buf.get_ref())
        .map_err(image::ImageError::IoError)
}

/// Reads an OpenEXR file's RGB channels (alpha dropped), refusing one larger than strata
/// renders before its pixels are allocated.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
    let mut reader =
        image::ImageReader::with_format(Cursor::new(bytes), image::ImageFormat::OpenExr);
    let side = MAX_IMAGE_SIDE as u64;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(side * side * 16 * 2);
    reader.limits(limits);
    let decoded = reader.decode().map_err(|cause| match cause {
        image::ImageError::Limits(_) => ImageError::Refused {
            path: path.to_path_buf(),
            reason: format!(
                "OpenEXR: larger than strata reads (at most {MAX_IMAGE_SIDE}x{MAX_IMAGE_SIDE} pixels)"
            ),
        },
        cause => ImageError::Exr {
            path: path.to_path_buf(),
            cause,
        },
    })?;
    let rgb = decoded.into_rgb32f();
    let (width, height) = rgb.dimensions();
    let pixels = rgb.pixels().map(|p| p.0).collect();
    Ok(Image {
        width,
        height,
        pixels,
    })
}

/// `cause` as an I/O error, for the writers that report those.
pub fn io_error(cause: image::ImageError) -> io::Error {
    match cause {
        image::ImageError::IoError(e) => e,
        e => io::Error::other(e),
    }
}
