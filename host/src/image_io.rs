//! Images: the linear float [`Image`] every renderer produces, and its files (8-bit PNG,
//! float PFM), written atomically.
//!
//! Every write goes to a temporary file in the target's directory and is renamed over the
//! target only once complete, so a failed write never leaves a partial file and never
//! destroys a good one that was there before (rename within a directory is atomic).

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A linear, unclamped RGB image, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    pub fn new(width: u32, height: u32) -> Self {
        Image {
            width,
            height,
            pixels: vec![[0.0; 3]; width as usize * height as usize],
        }
    }

    #[inline]
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    #[inline]
    pub fn set(&mut self, x: u32, y: u32, c: [f32; 3]) {
        self.pixels[y as usize * self.width as usize + x as usize] = c;
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{}: {source}", .path.display())]
    Io { path: PathBuf, source: io::Error },
    #[error("{}: PNG: {source}", .path.display())]
    Png {
        path: PathBuf,
        source: image::ImageError,
    },
    #[error("{}: PFM: {reason}", .path.display())]
    Pfm { path: PathBuf, reason: String },
    #[error("{}: not a PNG or PFM file (unrecognised first bytes)", .path.display())]
    UnknownFormat { path: PathBuf },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> ImageError + '_ {
    move |source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `path` atomically: `fill` writes the whole content to a temporary file beside
/// it, which replaces `path` only when `fill` and the flush succeeded. On any error the
/// temporary file is removed and `path` is as it was.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), ImageError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let err = io_err(path);
    let mut builder = tempfile::Builder::new();
    builder.prefix(".strata-").suffix(".tmp");
    // tempfile creates 0600 files; an image is an ordinary file (0666 less the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(io_err(path))?;
    {
        let mut w = BufWriter::new(tmp.as_file_mut());
        fill(&mut w).map_err(io_err(path))?;
        w.flush().map_err(io_err(path))?;
    }
    // Durable before it becomes visible: a crash after the rename must not expose a file
    // whose data never reached the disk.
    tmp.as_file().sync_all().map_err(io_err(path))?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

/// The 8-bit value SPEC "Output" stores: round(clamp(c, 0, 1) * 255), no gamma (NaN -> 0).
pub fn to_u8(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// 8-bit RGB PNG of the clamped image.
pub fn write_png(path: &Path, img: &Image) -> Result<(), ImageError> {
    use image::ImageEncoder;
    let bytes: Vec<u8> = img.pixels.iter().flatten().map(|&c| to_u8(c)).collect();
    let mut encode_error = None;
    let result = write_atomic(path, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(
                &bytes,
                img.width,
                img.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| {
                encode_error = Some(e);
                io::Error::other("PNG encoding failed")
            })
    });
    match (result, encode_error) {
        (Err(_), Some(source)) => Err(ImageError::Png {
            path: path.to_path_buf(),
            source,
        }),
        (r, _) => r,
    }
}

/// The PFM bytes of `img`: "PF\n<w> <h>\n-1.0\n" (negative scale: little-endian), then the
/// rows bottom to top, unclamped.
pub fn encode_pfm(img: &Image, w: &mut dyn Write) -> io::Result<()> {
    write!(w, "PF\n{} {}\n-1.0\n", img.width, img.height)?;
    for row in img.pixels.chunks(img.width.max(1) as usize).rev() {
        for c in row.iter().flatten() {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    Ok(())
}

/// Float RGB PFM of the unclamped linear image.
pub fn write_pfm(path: &Path, img: &Image) -> Result<(), ImageError> {
    write_atomic(path, |w| encode_pfm(img, w))
}

/// Reads a PNG (values / 255, or / 65535 for 16-bit; alpha dropped) or a PFM (RGB or
/// greyscale, either byte order), told apart by their first bytes.
pub fn read(path: &Path) -> Result<Image, ImageError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    if bytes.starts_with(b"\x89PNG") {
        decode_png(path, &bytes)
    } else if bytes.starts_with(b"PF") || bytes.starts_with(b"Pf") {
        decode_pfm(&bytes).map_err(|reason| ImageError::Pfm {
            path: path.to_path_buf(),
            reason,
        })
    } else {
        Err(ImageError::UnknownFormat {
            path: path.to_path_buf(),
        })
    }
}

fn decode_png(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
    let png =
        image::load_from_memory_with_format(bytes, image::ImageFormat::Png).map_err(|source| {
            ImageError::Png {
                path: path.to_path_buf(),
                source,
            }
        })?;
    let (width, height) = (png.width(), png.height());
    let pixels = match png.color().bytes_per_pixel() / png.color().channel_count() {
        1 => png
            .to_rgb8()
            .pixels()
            .map(|p| p.0.map(|c| c as f32 / 255.0))
            .collect(),
        _ => png
            .to_rgb16()
            .pixels()
            .map(|p| p.0.map(|c| c as f32 / 65535.0))
            .collect(),
    };
    Ok(Image {
        width,
        height,
        pixels,
    })
}

/// Parses a PFM: three whitespace-separated header tokens after the magic, exactly one
/// whitespace byte, then the samples.
pub fn decode_pfm(bytes: &[u8]) -> Result<Image, String> {
    let channels = match &bytes[..2.min(bytes.len())] {
        b"PF" => 3,
        b"Pf" => 1,
        _ => return Err("missing PF/Pf magic".into()),
    };
    let mut pos = 2;
    let mut token = || -> Result<&str, String> {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err("header ends early".into());
        }
        std::str::from_utf8(&bytes[start..pos]).map_err(|_| "header is not ASCII".into())
    };
    let width: u32 = token()?.parse().map_err(|e| format!("bad width: {e}"))?;
    let height: u32 = token()?.parse().map_err(|e| format!("bad height: {e}"))?;
    let scale: f32 = token()?.parse().map_err(|e| format!("bad scale: {e}"))?;
    if scale == 0.0 || !scale.is_finite() {
        return Err(format!("bad scale {scale}: must be finite and non-zero"));
    }
    // The one whitespace byte that ends the header.
    let data = &bytes[(pos + 1).min(bytes.len())..];
    // Checked: 2^31 x 2^31 x 12 bytes wraps to 0 in u64 and would pass the length test.
    let bytes_needed = (width as u64)
        .checked_mul(height as u64)
        .and_then(|n| n.checked_mul(channels as u64 * 4));
    if bytes_needed.is_none_or(|n| (data.len() as u64) < n) {
        return Err(format!(
            "{width}x{height} needs {} bytes of samples, found {}",
            bytes_needed.map_or("more than 2^64".to_string(), |n| n.to_string()),
            data.len()
        ));
    }
    let little = scale < 0.0;
    let value = |i: usize| {
        let b: [u8; 4] = data[i * 4..i * 4 + 4].try_into().unwrap();
        if little {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    let mut img = Image::new(width, height);
    for y in 0..height {
        // File rows run bottom to top.
        let row = (height - 1 - y) as usize * width as usize;
        for x in 0..width {
            let i = (row + x as usize) * channels;
            let c = if channels == 3 {
                [value(i), value(i + 1), value(i + 2)]
            } else {
                [value(i); 3]
            };
            img.set(x, y, c);
        }
    }
    Ok(img)
}
