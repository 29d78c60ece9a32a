//! Images: the linear float [`Image`] every renderer produces, and its files (8-bit PNG,
//! float PFM and OpenEXR, the last in exr.rs), written atomically.
//!
//! Every write goes through the output guard of [`crate::outputs`]: to a temporary file
//! in the target's directory, renamed over the target only once complete, so a failed
//! write never leaves a partial file and never destroys a good one that was there before.
//! [`Outputs`] does this for several images at once, checking every path before the work
//! that produces them, and renaming only when all are written.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::scene::MAX_IMAGE_SIDE;

/// A linear, unclamped RGB image, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 3]>,
}

/// An 8-bit RGB image (SPEC "Output"), row 0 at the top: what a PNG holds, and what a
/// GPU backend quantises on the device when no float output is asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct Image8 {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[u8; 3]>,
}

/// A rendered image as it came back: linear floats, or the 8-bit image (which a GPU
/// backend quantises on the device when only a PNG is wanted).
pub enum Rendered {
    Float(Image),
    Rgb8(Image8),
}

impl Image8 {
    /// The image as linear floats, each byte / 255.
    pub fn to_float(&self) -> Image {
        Image {
            width: self.width,
            height: self.height,
            pixels: self
                .pixels
                .iter()
                .map(|c| c.map(|b| b as f32 / 255.0))
                .collect(),
        }
    }

    pub fn new(width: u32, height: u32) -> Self {
        Image8 {
            width,
            height,
            pixels: vec![[0; 3]; width as usize * height as usize],
        }
    }
}

impl Image {
    /// The 8-bit image SPEC "Output" stores.
    pub fn to_rgb8(&self) -> Image8 {
        Image8 {
            width: self.width,
            height: self.height,
            pixels: self.pixels.iter().map(|c| c.map(to_u8)).collect(),
        }
    }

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
    // The cause is part of the message, not a `source`: `{:#}` of an error chain would
    // print it twice.
    #[error("{}: {cause}", .path.display())]
    Io { path: PathBuf, cause: io::Error },
    #[error("{}: PNG: {cause}", .path.display())]
    Png {
        path: PathBuf,
        cause: image::ImageError,
    },
    #[error("{}: PFM: {reason}", .path.display())]
    Pfm { path: PathBuf, reason: String },
    #[error("{}: OpenEXR: {cause}", .path.display())]
    Exr {
        path: PathBuf,
        cause: image::ImageError,
    },
    #[error("{}: not a PNG, PFM or OpenEXR file (unrecognised first bytes)", .path.display())]
    UnknownFormat { path: PathBuf },
    /// An output path strata will not write (a directory, a special file, the input...).
    #[error("{}: {reason}", .path.display())]
    Refused { path: PathBuf, reason: String },
}

use crate::outputs::{io_err, refused, OutputSet};

/// The file formats strata writes, named by the output's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit RGB, clamped to [0, 1], no gamma.
    Png,
    /// 32-bit float RGB, unclamped linear values.
    Pfm,
    /// OpenEXR, 32-bit float RGB, unclamped linear values, lossless.
    Exr,
}

impl Format {
    /// The format `path`'s extension names (`.png`, `.pfm` or `.exr`, any case); any other (or
    /// none) is refused rather than written as PNG bytes under a misleading name.
    pub fn from_extension(path: &Path) -> Result<Format, ImageError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        match ext.to_ascii_lowercase().as_str() {
            "png" => Ok(Format::Png),
            "pfm" => Ok(Format::Pfm),
            "exr" => Ok(Format::Exr),
            "" => Err(refused(
                path,
                "no file extension: name the format with .png (8-bit), .pfm or .exr (float)",
            )),
            _ => Err(refused(
                path,
                format!("strata writes .png (8-bit), .pfm and .exr (float) files, not .{ext}"),
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Format::Png => "PNG",
            Format::Pfm => "PFM",
            Format::Exr => "OpenEXR",
        }
    }

    /// Whether the format holds the unclamped floats (what `--float-out` must name).
    pub fn is_float(self) -> bool {
        matches!(self, Format::Pfm | Format::Exr)
    }

    fn encode(self, img: &Image, w: &mut dyn Write) -> Result<(), EncodeError> {
        match self {
            Format::Png => encode_png(&img.to_rgb8(), w),
            Format::Pfm => encode_pfm(img, w).map_err(EncodeError::Io),
            Format::Exr => {
                crate::exr::encode(img, w).map_err(|e| EncodeError::Io(crate::exr::io_error(e)))
            }
        }
    }
}

enum EncodeError {
    Io(io::Error),
    Png(image::ImageError),
}

/// Image files written as one transaction through the output guard
/// ([`crate::outputs`]): [`Outputs::prepare`] checks every path and creates each one's
/// temporary file before the work that produces the image, so a path that cannot be
/// written fails at once; [`Outputs::commit`] writes them all and renames them only when
/// every one is complete.
pub struct Outputs {
    set: OutputSet,
    formats: Vec<Format>,
}

impl Outputs {
    /// `outputs`: each path with the format to write there (None: the one its extension
    /// names, see [`Format::from_extension`]). `inputs`: files the work reads, which no
    /// output may replace. Two outputs naming one file are refused too.
    pub fn prepare(
        outputs: &[(&Path, Option<Format>)],
        inputs: &[&Path],
    ) -> Result<Outputs, ImageError> {
        let paths: Vec<&Path> = outputs.iter().map(|&(p, _)| p).collect();
        let checked = crate::outputs::check(&paths, inputs)?;
        let formats = outputs
            .iter()
            .map(|&(path, format)| match format {
                Some(f) => Ok(f),
                None => Format::from_extension(path),
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Outputs {
            set: checked.open()?,
            formats,
        })
    }

    /// Writes `img` to every output, each in its format.
    pub fn commit(self, img: &Image) -> Result<(), ImageError> {
        self.commit_with(|format, w| format.encode(img, w))
    }

    /// [`Outputs::commit`] of an 8-bit image (read back quantised from a GPU): PNG
    /// outputs only, since the floats a PFM holds are gone.
    pub fn commit_rgb8(self, img: &Image8) -> Result<(), ImageError> {
        self.commit_with(|format, w| match format {
            Format::Png => encode_png(img, w),
            Format::Pfm | Format::Exr => Err(EncodeError::Io(io::Error::other(format!(
                "an 8-bit image has no floats to write as {}",
                format.name()
            )))),
        })
    }

    fn commit_with<F>(self, mut fill: F) -> Result<(), ImageError>
    where
        F: FnMut(Format, &mut dyn Write) -> Result<(), EncodeError>,
    {
        let formats = self.formats;
        self.set
            .commit_with(|i, path, w| match fill(formats[i], w) {
                Ok(()) => Ok(()),
                Err(EncodeError::Io(e)) => Err(io_err(path)(e)),
                Err(EncodeError::Png(cause)) => Err(ImageError::Png {
                    path: path.to_path_buf(),
                    cause,
                }),
            })
    }
}

/// Writes `path` atomically through the output guard, for an output that no input of the
/// command could be: see [`crate::outputs::write_file`], which names the inputs.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), ImageError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    crate::outputs::write_file(path, &[], fill)
}

/// The 8-bit value SPEC "Output" stores: round(clamp(c, 0, 1) * 255), no gamma (NaN -> 0);
/// the kernels' own function, so a GPU-quantised image is byte for byte this one.
pub use strata_kernels::quantize::to_u8;

/// 8-bit RGB PNG of the clamped image.
pub fn write_png(path: &Path, img: &Image) -> Result<(), ImageError> {
    Outputs::prepare(&[(path, Some(Format::Png))], &[])?.commit(img)
}

/// 8-bit RGB PNG of an 8-bit image.
pub fn write_png8(path: &Path, img: &Image8) -> Result<(), ImageError> {
    Outputs::prepare(&[(path, Some(Format::Png))], &[])?.commit_rgb8(img)
}

fn encode_png(img: &Image8, w: &mut dyn Write) -> Result<(), EncodeError> {
    use image::ImageEncoder;
    image::codecs::png::PngEncoder::new(w)
        .write_image(
            bytemuck::cast_slice(&img.pixels),
            img.width,
            img.height,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| match e {
            image::ImageError::IoError(e) => EncodeError::Io(e),
            e => EncodeError::Png(e),
        })
}

/// The PFM bytes of `img`: "PF\n<w> <h>\n-1.0\n" (negative scale: little-endian), then the
/// rows bottom to top, unclamped.
pub fn encode_pfm(img: &Image, w: &mut dyn Write) -> io::Result<()> {
    write!(w, "PF\n{} {}\n-1.0\n", img.width, img.height)?;
    for row in img.pixels.chunks(img.width.max(1) as usize).rev() {
        if cfg!(target_endian = "little") {
            // A row's floats are its little-endian bytes as they lie: one write a row,
            // not one a float (an 8192-wide image has 201 million floats).
            w.write_all(bytemuck::cast_slice(row))?;
        } else {
            for c in row.iter().flatten() {
                w.write_all(&c.to_le_bytes())?;
            }
        }
    }
    Ok(())
}

/// Float RGB PFM of the unclamped linear image.
pub fn write_pfm(path: &Path, img: &Image) -> Result<(), ImageError> {
    Outputs::prepare(&[(path, Some(Format::Pfm))], &[])?.commit(img)
}

/// Reads a PNG (values / 255, or / 65535 for 16-bit; alpha dropped), a PFM (RGB or
/// greyscale, either byte order) or an OpenEXR file (RGB), told apart by their first
/// bytes.
pub fn read(path: &Path) -> Result<Image, ImageError> {
    read_with_format(path).map(|(image, _)| image)
}

/// [`read`], with the format the file turned out to be.
pub fn read_with_format(path: &Path) -> Result<(Image, Format), ImageError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    if bytes.starts_with(b"\x89PNG") {
        Ok((decode_png(path, &bytes)?, Format::Png))
    } else if bytes.starts_with(b"PF") || bytes.starts_with(b"Pf") {
        let image = decode_pfm(&bytes).map_err(|reason| ImageError::Pfm {
            path: path.to_path_buf(),
            reason,
        })?;
        Ok((image, Format::Pfm))
    } else if crate::exr::is_exr(&bytes) {
        Ok((crate::exr::decode(path, &bytes)?, Format::Exr))
    } else {
        Err(ImageError::UnknownFormat {
            path: path.to_path_buf(),
        })
    }
}

/// The PNG decoder's limits: room for the largest image strata renders (a side of
/// [`MAX_IMAGE_SIDE`]) in any PNG colour type, up to 16-bit RGBA, and no more, so an
/// absurd header is refused before its buffer is allocated. (The image crate's default
/// of 512 MiB is below what strata's own largest PNG needs.)
pub fn png_limits() -> image::Limits {
    let side = MAX_IMAGE_SIDE as u64;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(side * side * 8);
    limits
}

fn decode_png(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
    let png_err = |cause| ImageError::Png {
        path: path.to_path_buf(),
        cause,
    };
    let mut reader =
        image::ImageReader::with_format(io::Cursor::new(bytes), image::ImageFormat::Png);
    reader.limits(png_limits());
    let png = reader.decode().map_err(|cause| match cause {
        image::ImageError::Limits(_) => refused(
            path,
            format!(
                "PNG: larger than strata reads (at most {MAX_IMAGE_SIDE}x{MAX_IMAGE_SIDE} pixels)"
            ),
        ),
        cause => png_err(cause),
    })?;
    let (width, height) = (png.width(), png.height());
    let pixels = match png.color().bytes_per_pixel() / png.color().channel_count() {
        1 => png
            .into_rgb8()
            .pixels()
            .map(|p| p.0.map(|c| c as f32 / 255.0))
            .collect(),
        _ => png
            .into_rgb16()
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
/// whitespace byte, then exactly the samples the size calls for (nothing after them).
pub fn decode_pfm(bytes: &[u8]) -> Result<Image, String> {
    let header = crate::image_stream::PfmHeader::parse(bytes)?;
    let data = &bytes[header.data_start..];
    header.check_length(data.len() as u64)?;
    let row_bytes = header.width as usize * header.channels * 4;
    let mut pixels = Vec::with_capacity(header.width as usize * header.height as usize);
    let mut row = Vec::with_capacity(header.width as usize);
    // File rows run bottom to top.
    for chunk in data.chunks_exact(row_bytes.max(1)).rev() {
        header.decode_row(chunk, &mut row);
        pixels.extend_from_slice(&row);
    }
    Ok(Image {
        width: header.width,
        height: header.height,
        pixels,
    })
}
