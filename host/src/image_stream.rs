//! Images read a row at a time, top to bottom, so that a comparison of two images holds a
//! few rows rather than both images (`strata compare`): PNG rows through the png crate's
//! row reader, PFM rows read from their place in the file (a PFM stores its rows bottom
//! first). An interlaced PNG (which strata never writes) and an OpenEXR file are read
//! whole, since their rows do not come in order.

use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use crate::image_io::{self, Format, Image, ImageError};
use crate::scene::MAX_IMAGE_SIDE;

/// The header of a PFM: "PF" (RGB) or "Pf" (grey), width, height and scale (negative:
/// little-endian), each after whitespace, and one whitespace byte before the samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PfmHeader {
    pub width: u32,
    pub height: u32,
    pub channels: usize,
    pub little_endian: bool,
    /// Where the samples begin.
    pub data_start: usize,
}

impl PfmHeader {
    /// Parses the header at the start of `bytes`.
    pub fn parse(bytes: &[u8]) -> Result<PfmHeader, String> {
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
        Ok(PfmHeader {
            width,
            height,
            channels,
            little_endian: scale < 0.0,
            data_start: (pos + 1).min(bytes.len()),
        })
    }

    /// Checks that the file's `samples` bytes after the header are exactly the image's
    /// (a header may claim any size, so this comes before anything is allocated).
    pub fn check_length(&self, samples: u64) -> Result<(), String> {
        let (width, height) = (self.width, self.height);
        let needed = (width as u64)
            .checked_mul(height as u64)
            .and_then(|n| n.checked_mul(self.channels as u64 * 4));
        match needed {
            Some(n) if n == samples => Ok(()),
            Some(n) if n < samples => Err(format!(
                "{} bytes after the {width}x{height} image's {n} bytes of samples (trailing \
                 data: not a PFM strata wrote, or two files run together)",
                samples - n
            )),
            Some(n) => Err(format!(
                "{width}x{height} needs {n} bytes of samples, found {samples}"
            )),
            None => Err(format!(
                "{width}x{height}: too large a size (the file has {samples} bytes of samples)"
            )),
        }
    }

    fn row_bytes(&self) -> usize {
        self.width as usize * self.channels * 4
    }

    /// One row of samples as RGB.
    pub fn decode_row(&self, bytes: &[u8], out: &mut Vec<[f32; 3]>) {
        let value = |b: &[u8]| {
            let b: [u8; 4] = b.try_into().expect("4 bytes");
            if self.little_endian {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            }
        };
        out.clear();
        out.extend(bytes.chunks_exact(self.channels * 4).map(|p| {
            if self.channels == 3 {
                [value(&p[0..4]), value(&p[4..8]), value(&p[8..12])]
            } else {
                [value(p); 3]
            }
        }));
    }
}

/// An image file being read top row first.
pub struct Rows {
    pub width: u32,
    pub height: u32,
    pub format: Format,
    path: PathBuf,
    next: u32,
    source: Source,
}

enum Source {
    Png(Box<png::Reader<BufReader<File>>>),
    Pfm {
        file: BufReader<File>,
        header: PfmHeader,
        buf: Vec<u8>,
    },
    Whole(Image),
}

impl Rows {
    /// Opens `path`, told apart by its first bytes as [`image_io::read`] does.
    pub fn open(path: &Path) -> Result<Rows, ImageError> {
        let io_err = |cause: io::Error| ImageError::Io {
            path: path.to_path_buf(),
            cause,
        };
        let mut file = BufReader::new(File::open(path).map_err(io_err)?);
        let start = file.fill_buf().map_err(io_err)?.to_vec();
        let rows = |width, height, format, source| Rows {
            width,
            height,
            format,
            path: path.to_path_buf(),
            next: 0,
            source,
        };
        if start.starts_with(b"\x89PNG") {
            let png = open_png(path, file)?;
            let info = png.info();
            let (w, h) = (info.width, info.height);
            if info.interlaced {
                let image = image_io::read(path)?;
                return Ok(rows(w, h, Format::Png, Source::Whole(image)));
            }
            Ok(rows(w, h, Format::Png, Source::Png(Box::new(png))))
        } else if start.starts_with(b"PF") || start.starts_with(b"Pf") {
            let pfm_err = |reason| ImageError::Pfm {
                path: path.to_path_buf(),
                reason,
            };
            let header = PfmHeader::parse(&start).map_err(pfm_err)?;
            let len = file.get_ref().metadata().map_err(io_err)?.len();
            header
                .check_length(len.saturating_sub(header.data_start as u64))
                .map_err(pfm_err)?;
            let (w, h) = (header.width, header.height);
            let buf = vec![0; header.row_bytes()];
            Ok(rows(w, h, Format::Pfm, Source::Pfm { file, header, buf }))
        } else if crate::exr::is_exr(&start) {
            let image = image_io::read(path)?;
            let (w, h) = (image.width, image.height);
            Ok(rows(w, h, Format::Exr, Source::Whole(image)))
        } else {
            Err(ImageError::UnknownFormat {
                path: path.to_path_buf(),
            })
        }
    }

    /// The next row (top first) into `out`; an error once every row has been read.
    pub fn next_row(&mut self, out: &mut Vec<[f32; 3]>) -> Result<(), ImageError> {
        let y = self.next;
        if y >= self.height {
            return Err(self.truncated("asked for a row past the last"));
        }
        self.next += 1;
        match &mut self.source {
            Source::Whole(image) => {
                let w = image.width as usize;
                out.clear();
                out.extend_from_slice(&image.pixels[y as usize * w..(y as usize + 1) * w]);
            }
            Source::Pfm { file, header, buf } => {
                // File rows run bottom to top.
                let at = header.data_start as u64 + (self.height - 1 - y) as u64 * buf.len() as u64;
                let read = file
                    .seek(SeekFrom::Start(at))
                    .and_then(|_| file.read_exact(buf));
                if let Err(cause) = read {
                    return Err(ImageError::Io {
                        path: self.path.clone(),
                        cause,
                    });
                }
                header.decode_row(buf, out);
            }
            Source::Png(png) => {
                let (color, depth) = png.output_color_type();
                let row = match png.next_row() {
                    Ok(Some(row)) => row,
                    Ok(None) => return Err(self.truncated("the image data ends early")),
                    Err(e) => return Err(png_error(&self.path, e)),
                };
                png_row(row.data(), color.samples(), depth, out);
            }
        }
        Ok(())
    }

    fn truncated(&self, why: &str) -> ImageError {
        ImageError::Refused {
            path: self.path.clone(),
            reason: format!("{}: {why}", self.format.name()),
        }
    }
}

fn open_png(
    path: &Path,
    file: BufReader<File>,
) -> Result<png::Reader<BufReader<File>>, ImageError> {
    // A row of the widest image strata reads, in the widest PNG pixel (16-bit RGBA),
    // with room for the decoder's own buffers.
    let limits = png::Limits {
        bytes: MAX_IMAGE_SIDE as usize * 8 * 4 + (16 << 20),
    };
    let mut decoder = png::Decoder::new_with_limits(file, limits);
    decoder.set_transformations(png::Transformations::EXPAND);
    let too_large = || ImageError::Refused {
        path: path.to_path_buf(),
        reason: format!(
            "PNG: larger than strata reads (at most {MAX_IMAGE_SIDE}x{MAX_IMAGE_SIDE} pixels)"
        ),
    };
    let reader = decoder.read_info().map_err(|e| match e {
        // A row of an absurd width is past the limit before the size is seen.
        png::DecodingError::LimitsExceeded => too_large(),
        e => png_error(path, e),
    })?;
    let info = reader.info();
    if info.width > MAX_IMAGE_SIDE || info.height > MAX_IMAGE_SIDE {
        return Err(too_large());
    }
    Ok(reader)
}

fn png_error(path: &Path, e: png::DecodingError) -> ImageError {
    let cause = match e {
        png::DecodingError::IoError(e) => image::ImageError::IoError(e),
        e => image::ImageError::Decoding(image::error::DecodingError::new(
            image::ImageFormat::Png.into(),
            e,
        )),
    };
    ImageError::Png {
        path: path.to_path_buf(),
        cause,
    }
}

/// A decoded PNG row (after EXPAND: grey, grey+alpha, RGB or RGBA, 8 or 16 bits) as
/// linear RGB, each value / 255 or / 65535, alpha dropped.
fn png_row(data: &[u8], samples: usize, depth: png::BitDepth, out: &mut Vec<[f32; 3]>) {
    let sixteen = depth == png::BitDepth::Sixteen;
    let size = if sixteen { 2 } else { 1 };
    let value = |p: &[u8], i: usize| {
        if sixteen {
            u16::from_be_bytes([p[2 * i], p[2 * i + 1]]) as f32 / 65535.0
        } else {
            p[i] as f32 / 255.0
        }
    };
    out.clear();
    out.extend(data.chunks_exact(samples * size).map(|p| {
        if samples >= 3 {
            [value(p, 0), value(p, 1), value(p, 2)]
        } else {
            [value(p, 0); 3]
        }
    }));
}
