//! Images: the linear float [`Image`] every renderer produces, and its files (8-bit PNG,
//! float PFM and OpenEXR, the last in exr.rs), written atomically.
//!
//! Every write goes to a temporary file in the target's directory and is renamed over the
//! target only once complete, so a failed write never leaves a partial file and never
//! destroys a good one that was there before (rename within a directory is atomic).
//! [`Outputs`] does this for several files at once, checking every path before the work
//! that produces the image, and renaming only when all are written.

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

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

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> ImageError + '_ {
    move |cause| ImageError::Io {
        path: path.to_path_buf(),
        cause: plain(cause),
    }
}

/// `e` without the path tempfile adds to its messages: that path is the hidden temporary
/// file, which means nothing to the user, whose own path the message already names.
fn plain(e: io::Error) -> io::Error {
    match e.raw_os_error() {
        Some(code) => io::Error::from_raw_os_error(code),
        None => e,
    }
}

fn refused(path: &Path, reason: impl Into<String>) -> ImageError {
    ImageError::Refused {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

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

/// The temporary files now on disk, so that a signal handler can remove them before the
/// process exits (destructors do not run then). Creation and renaming hold the lock, so a
/// handler never sees a file that is half registered or half renamed.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Removes every temporary output file strata has open; for a SIGINT/SIGTERM handler
/// that exits right after. Later commits of those outputs fail rather than rename.
pub fn remove_temporaries() {
    for path in live().drain(..) {
        let _ = std::fs::remove_file(path);
    }
}

/// Where an output's bytes go, and how it is recognised when it names the same file as
/// another path.
struct Target {
    /// The path as the user gave it (every message names this one).
    path: PathBuf,
    /// The file replaced: `path`, or the file a symbolic link at `path` points to.
    file: PathBuf,
    /// The canonical directory of `file` joined with its name.
    key: PathBuf,
    /// Device and inode of the existing file, if there is one.
    id: Option<(u64, u64)>,
}

#[cfg(unix)]
fn file_id(m: &std::fs::Metadata) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    Some((m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn file_id(_: &std::fs::Metadata) -> Option<(u64, u64)> {
    None
}

fn special_kind(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    let _ = t;
    "not a regular file"
}

/// Checks that `path` can take an output: a regular file (replaced), a symbolic link to
/// one (its target is replaced, the link kept, as `cp` does), or a new name in an existing
/// directory. Directories and special files (FIFOs, devices, sockets) are refused: an
/// output is written beside its target and renamed over it, which would replace the
/// special file itself with a regular one.
fn resolve(path: &Path) -> Result<Target, ImageError> {
    if path.as_os_str().is_empty() {
        return Err(refused(path, "empty output path"));
    }
    let mut file = path.to_path_buf();
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => {
            file = std::fs::canonicalize(path).map_err(|e| {
                refused(
                    path,
                    format!(
                        "a symbolic link whose target cannot be followed ({}); strata writes \
                         through a link only to an existing file",
                        plain(e)
                    ),
                )
            })?;
            Some(std::fs::metadata(&file).map_err(io_err(path))?)
        }
        Ok(m) => Some(m),
        Err(e) if e.kind() == io::ErrorKind::NotFound => None,
        Err(e) => return Err(io_err(path)(e)),
    };
    if let Some(m) = &meta {
        if m.is_dir() {
            return Err(refused(
                path,
                "is a directory; give a file name, e.g. DIR/out.png",
            ));
        }
        if !m.is_file() {
            return Err(refused(
                path,
                format!(
                    "is {}; strata writes outputs only as regular files (it would replace \
                     the special file with one)",
                    special_kind(m.file_type())
                ),
            ));
        }
    }
    let name = file
        .file_name()
        .ok_or_else(|| refused(path, "names no file"))?
        .to_owned();
    let dir = match file.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let dir_meta = std::fs::metadata(&dir).map_err(|e| {
        refused(
            path,
            format!(
                "cannot write into directory {}: {}",
                dir.display(),
                plain(e)
            ),
        )
    })?;
    if !dir_meta.is_dir() {
        return Err(refused(
            path,
            format!("{} is not a directory", dir.display()),
        ));
    }
    let key = std::fs::canonicalize(&dir)
        .map_err(io_err(path))?
        .join(name);
    Ok(Target {
        path: path.to_path_buf(),
        file,
        key,
        id: meta.as_ref().and_then(file_id),
    })
}

impl Target {
    fn same_file(&self, other: &Target) -> bool {
        self.key == other.key || (self.id.is_some() && self.id == other.id)
    }
}

/// An output's temporary file, beside its target, registered for signal cleanup.
struct Temp {
    file: Option<tempfile::NamedTempFile>,
}

impl Temp {
    fn create(target: &Target) -> Result<Temp, ImageError> {
        let dir = match target.file.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let mut builder = tempfile::Builder::new();
        builder.prefix(".strata-").suffix(".tmp");
        // tempfile creates 0600 files; an image is an ordinary file (0666 less the umask).
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let mut live = live();
        let file = builder.tempfile_in(dir).map_err(|e| {
            refused(
                &target.path,
                format!("cannot create a file in {}: {}", dir.display(), plain(e)),
            )
        })?;
        live.push(file.path().to_path_buf());
        Ok(Temp { file: Some(file) })
    }

    fn file(&mut self) -> &mut std::fs::File {
        self.file.as_mut().expect("live temporary").as_file_mut()
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            let mut live = live();
            live.retain(|p| p != file.path());
            drop(file); // removes it
        }
    }
}

/// Output files written as one transaction. [`Outputs::prepare`] checks every path and
/// creates each one's temporary file before the work that produces the image, so a path
/// that cannot be written fails at once; [`Outputs::commit`] fills and flushes every
/// temporary and only then renames them over their targets. On any error every
/// temporary is removed and every target is as it was; a SIGINT/SIGTERM handler calling
/// [`remove_temporaries`] does the same.
pub struct Outputs {
    items: Vec<(Target, Format, Temp)>,
}

impl Outputs {
    /// `outputs`: each path with the format to write there (None: the one its extension
    /// names, see [`Format::from_extension`]). `inputs`: files the work reads, which no
    /// output may replace. Two outputs naming one file are refused too.
    pub fn prepare(
        outputs: &[(&Path, Option<Format>)],
        inputs: &[&Path],
    ) -> Result<Outputs, ImageError> {
        let mut targets: Vec<(Target, Format)> = Vec::new();
        for &(path, format) in outputs {
            let t = resolve(path)?;
            for input in inputs {
                let same = std::fs::metadata(input)
                    .ok()
                    .and_then(|m| file_id(&m))
                    .is_some_and(|id| t.id == Some(id));
                if same {
                    return Err(refused(
                        path,
                        format!(
                            "is the input {}; writing there would destroy it",
                            input.display()
                        ),
                    ));
                }
            }
            if let Some((other, _)) = targets.iter().find(|(o, _)| o.same_file(&t)) {
                return Err(refused(
                    path,
                    format!(
                        "names the same file as the output {}; give each output its own file",
                        other.path.display()
                    ),
                ));
            }
            let format = match format {
                Some(f) => f,
                None => Format::from_extension(path)?,
            };
            targets.push((t, format));
        }
        let mut items = Vec::with_capacity(targets.len());
        for (t, format) in targets {
            let temp = Temp::create(&t)?;
            items.push((t, format, temp));
        }
        Ok(Outputs { items })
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

    fn commit_with<F>(mut self, mut fill: F) -> Result<(), ImageError>
    where
        F: FnMut(Format, &mut dyn Write) -> Result<(), EncodeError>,
    {
        for (target, format, temp) in &mut self.items {
            let path = target.path.as_path();
            let file = temp.file();
            let mut w = BufWriter::new(&mut *file);
            match fill(*format, &mut w) {
                Ok(()) => {}
                Err(EncodeError::Io(e)) => return Err(io_err(path)(e)),
                Err(EncodeError::Png(cause)) => {
                    return Err(ImageError::Png {
                        path: path.to_path_buf(),
                        cause,
                    })
                }
            }
            w.flush().map_err(io_err(path))?;
            drop(w);
            // Durable before it becomes visible: a crash after the rename must not expose
            // a file whose data never reached the disk.
            file.sync_all().map_err(io_err(path))?;
        }
        let mut live = live();
        // Every temporary still in place before the first rename, so that (short of a
        // crash or a race with another process) either all outputs change or none do.
        for (target, _, temp) in &mut self.items {
            let file = temp.file.as_ref().expect("live temporary");
            let open = file.as_file().metadata().map_err(io_err(&target.path))?;
            let named = std::fs::symlink_metadata(file.path()).ok();
            let intact = live.iter().any(|p| p == file.path())
                && named.is_some_and(|m| file_id(&m) == file_id(&open));
            if !intact {
                return Err(refused(
                    &target.path,
                    "its temporary file disappeared before the outputs were renamed; no \
                     output was changed",
                ));
            }
        }
        for (target, _, temp) in &mut self.items {
            let file = temp.file.take().expect("live temporary");
            let tmp_path = file.path().to_path_buf();
            let result = file.persist(&target.file);
            live.retain(|p| p != &tmp_path);
            result.map_err(|e| io_err(&target.path)(e.error))?;
        }
        Ok(())
    }
}

/// Writes `path` atomically: `fill` writes the whole content to a temporary file beside
/// it, which replaces `path` only when `fill` and the flush succeeded. On any error the
/// temporary file is removed and `path` is as it was. `path` is checked as
/// [`Outputs::prepare`] checks it.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), ImageError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let mut fill = Some(fill);
    Outputs::prepare(&[(path, Some(Format::Pfm))], &[])?
        .commit_with(|_, w| (fill.take().expect("one output"))(w).map_err(EncodeError::Io))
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
        for c in row.iter().flatten() {
            w.write_all(&c.to_le_bytes())?;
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
