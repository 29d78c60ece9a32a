//! The guard every file strata writes goes through: images, tiles' sidecars, scenes,
//! JSON, reports.
//!
//! [`check`] refuses, before any work, an output that cannot be written or that is one
//! of the command's inputs (by canonical path and by device and inode, so through
//! symbolic and hard links); [`Checked::open`] then takes an advisory lock on each output
//! and creates its temporary file beside it; [`OutputSet::commit_with`] fills and flushes
//! every temporary and only then renames them over their targets, so either every output
//! changes or none does, and a failed write never leaves a partial file.
//!
//! A temporary file is `.strata-XXXXXX.tmp`, locked (flock) by its writer for as long as
//! it exists. A signal handler removes the live ones through [`remove_temporaries`];
//! one left behind by a process that could not clean up (SIGKILL, a crash, a power cut)
//! is recognised by its name, a modification time before this process started and a lock
//! that nobody holds (locks die with their process), and removed by the next write into
//! its directory. The lock of an output is `.NAME.strata-lock` beside it, held from the
//! check to the last rename and removed after, so a second process writing the same
//! output fails at once rather than mixing its files with the first one's.

use std::collections::HashSet;
use std::fs::{File, TryLockError};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{LazyLock, Mutex, MutexGuard};
use std::time::SystemTime;

use crate::image_io::ImageError;

/// The temporary and lock files now on disk, so that a signal handler can remove them
/// before the process exits (destructors do not run then). Creation and renaming hold the
/// lock, so a handler never sees a file that is half registered or half renamed.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Outputs renamed into place by this process, for the message of an interruption.
static COMMITTED: AtomicUsize = AtomicUsize::new(0);

/// When this process started (first asked: [`mark_start`] asks early in main). A stale
/// temporary is one modified before it.
static START: LazyLock<SystemTime> = LazyLock::new(SystemTime::now);

/// Directories already swept of stale temporaries by this process.
static SWEPT: Mutex<Option<HashSet<PathBuf>>> = Mutex::new(None);

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Records the process's start time, the age a stale temporary must have.
pub fn mark_start() {
    LazyLock::force(&START);
}

/// Removes every temporary output file and output lock strata has open, for a signal
/// handler that exits right after; returns how many temporaries there were. Later commits
/// of those outputs fail rather than rename.
pub fn remove_temporaries() -> usize {
    let mut live = live();
    let temporaries = live.iter().filter(|p| is_temporary_name(p)).count();
    for path in live.drain(..) {
        let _ = std::fs::remove_file(path);
    }
    temporaries
}

/// How many outputs this process has renamed into place.
pub fn committed() -> usize {
    COMMITTED.load(Ordering::SeqCst)
}

const TEMP_PREFIX: &str = ".strata-";
const TEMP_SUFFIX: &str = ".tmp";
const LOCK_SUFFIX: &str = ".strata-lock";

fn is_temporary_name(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with(TEMP_PREFIX) && n.ends_with(TEMP_SUFFIX))
}

fn is_lock_name(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with('.') && n.ends_with(LOCK_SUFFIX))
}

/// The error of writing output `path`.
pub fn io_err(path: &Path) -> impl FnOnce(io::Error) -> ImageError + '_ {
    move |cause| ImageError::Io {
        path: path.to_path_buf(),
        cause: plain(cause),
    }
}

/// `e` without the path tempfile adds to its messages: that path is the hidden temporary
/// file, which means nothing to the user, whose own path the message already names.
pub(crate) fn plain(e: io::Error) -> io::Error {
    match e.raw_os_error() {
        Some(code) => io::Error::from_raw_os_error(code),
        None => e,
    }
}

pub(crate) fn refused(path: &Path, reason: impl Into<String>) -> ImageError {
    ImageError::Refused {
        path: path.to_path_buf(),
        reason: reason.into(),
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

fn parent_of(file: &Path) -> &Path {
    match file.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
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
    let dir = parent_of(&file);
    let dir_meta = std::fs::metadata(dir).map_err(|e| {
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
    let key = std::fs::canonicalize(dir).map_err(io_err(path))?.join(name);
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

/// Outputs whose paths passed [`check`]; [`Checked::open`] locks them and creates their
/// temporary files.
pub struct Checked {
    targets: Vec<Target>,
}

/// Checks every output before the work that produces it: each can be written (see
/// [`resolve`]), none is one of `inputs` (the files the work reads, compared through
/// symbolic and hard links), and no two name one file.
pub fn check(outputs: &[&Path], inputs: &[&Path]) -> Result<Checked, ImageError> {
    // Inputs that exist, as canonical path and device and inode.
    type Known<'a> = (&'a Path, Option<PathBuf>, Option<(u64, u64)>);
    let inputs: Vec<Known> = inputs
        .iter()
        .map(|&p| {
            let id = std::fs::metadata(p).ok().and_then(|m| file_id(&m));
            (p, std::fs::canonicalize(p).ok(), id)
        })
        .collect();
    let mut targets: Vec<Target> = Vec::new();
    for &path in outputs {
        let t = resolve(path)?;
        let input = inputs.iter().find(|(_, canonical, id)| {
            canonical.as_ref() == Some(&t.key) || (id.is_some() && t.id == *id)
        });
        if let Some((input, _, _)) = input {
            return Err(refused(
                path,
                format!(
                    "is the input {}; writing there would destroy it",
                    input.display()
                ),
            ));
        }
        if let Some(other) = targets.iter().find(|o| o.same_file(&t)) {
            return Err(refused(
                path,
                format!(
                    "names the same file as the output {}; give each output its own file",
                    other.path.display()
                ),
            ));
        }
        targets.push(t);
    }
    Ok(Checked { targets })
}

impl Checked {
    /// Locks every output (failing at once if another process holds one) and creates each
    /// one's temporary file.
    pub fn open(self) -> Result<OutputSet, ImageError> {
        // In one order, so that of two processes whose sets overlap the first to reach a
        // shared output is the one that goes on.
        let mut order: Vec<&Target> = self.targets.iter().collect();
        order.sort_by(|a, b| a.key.cmp(&b.key));
        let mut locks = Vec::with_capacity(order.len());
        for t in order {
            locks.push(OutputLock::take(t)?);
        }
        let mut items = Vec::with_capacity(self.targets.len());
        for t in self.targets {
            let temp = Temp::create(&t)?;
            items.push((t, temp));
        }
        Ok(OutputSet {
            items,
            _locks: locks,
        })
    }
}

/// The lock file of one output, held (flock) while this process writes the output.
struct OutputLock {
    path: PathBuf,
    _file: File,
}

fn lock_path(t: &Target) -> PathBuf {
    let name = t.key.file_name().unwrap_or_default().to_string_lossy();
    // A name near the file system's limit of 255 bytes gets a shorter lock name.
    let lock = if name.len() + LOCK_SUFFIX.len() < 250 {
        format!(".{name}{LOCK_SUFFIX}")
    } else {
        format!(".{:08x}{LOCK_SUFFIX}", crc32fast::hash(name.as_bytes()))
    };
    parent_of(&t.file).join(lock)
}

impl OutputLock {
    fn take(t: &Target) -> Result<OutputLock, ImageError> {
        let path = lock_path(t);
        // A holder removes the lock file before it unlocks, so a lock taken on a file no
        // longer at `path` guards nothing: try again on the new one.
        loop {
            let mut live = live();
            let file = std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(|e| {
                    refused(
                        &t.path,
                        format!("cannot create the lock {}: {}", path.display(), plain(e)),
                    )
                })?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    return Err(refused(
                        &t.path,
                        format!(
                            "another strata process is writing this output (it holds {}); \
                             wait for it to finish or choose another name",
                            path.display()
                        ),
                    ))
                }
                // A file system without locks: written unguarded, as any tool would.
                Err(TryLockError::Error(_)) => {}
            }
            let same = match (file.metadata(), std::fs::symlink_metadata(&path)) {
                (Ok(open), Ok(named)) => file_id(&open) == file_id(&named),
                _ => false,
            };
            if same {
                live.push(path.clone());
                return Ok(OutputLock { path, _file: file });
            }
        }
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let mut live = live();
        if let Some(i) = live.iter().position(|p| p == &self.path) {
            live.swap_remove(i);
            // Removed while still held (the file closes after): see OutputLock::take.
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Removes, once per directory and process, the temporaries and output locks that a
/// process which could not clean up left in `dir`: strata's names, modified before this
/// process started, and unlocked (their writer is gone: a lock dies with its process).
fn sweep_stale(dir: &Path) {
    let key = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    {
        let mut swept = SWEPT.lock().unwrap_or_else(|p| p.into_inner());
        if !swept.get_or_insert_with(HashSet::new).insert(key) {
            return;
        }
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if !is_temporary_name(&path) && !is_lock_name(&path) {
            continue;
        }
        let old = entry
            .metadata()
            .and_then(|m| m.modified())
            .is_ok_and(|t| t < *START);
        if !old || live().contains(&path) {
            continue;
        }
        let Ok(file) = File::open(&path) else {
            continue;
        };
        if file.try_lock().is_ok() {
            // Removed while locked: a process that opened it meanwhile finds its lock
            // on a file no longer at the path, and takes a new one.
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// An output's temporary file, beside its target, locked by this process and registered
/// for signal cleanup.
struct Temp {
    file: Option<tempfile::NamedTempFile>,
}

impl Temp {
    fn create(target: &Target) -> Result<Temp, ImageError> {
        let dir = parent_of(&target.file);
        sweep_stale(dir);
        let mut builder = tempfile::Builder::new();
        builder.prefix(TEMP_PREFIX).suffix(TEMP_SUFFIX);
        // tempfile creates 0600 files; an output is an ordinary file (0666 less the umask).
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
        // Held until the file is renamed or removed: what tells a live temporary from a
        // stale one (sweep_stale). A file system without locks just goes unswept.
        let _ = file.as_file().try_lock();
        live.push(file.path().to_path_buf());
        Ok(Temp { file: Some(file) })
    }

    fn file(&mut self) -> &mut File {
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

/// Output files written as one transaction: see the module's documentation. On any error
/// every temporary is removed and every target is as it was; a signal handler calling
/// [`remove_temporaries`] does the same.
pub struct OutputSet {
    items: Vec<(Target, Temp)>,
    _locks: Vec<OutputLock>,
}

impl OutputSet {
    /// [`check`] and [`Checked::open`] at once.
    pub fn prepare(outputs: &[&Path], inputs: &[&Path]) -> Result<OutputSet, ImageError> {
        check(outputs, inputs)?.open()
    }

    /// Writes every output: `fill(i, path, w)` writes the whole content of output `i`
    /// (named `path` as the user gave it) to `w`; once all are written and flushed to
    /// disk they are renamed over their targets.
    pub fn commit_with<F>(mut self, mut fill: F) -> Result<(), ImageError>
    where
        F: FnMut(usize, &Path, &mut dyn Write) -> Result<(), ImageError>,
    {
        for (i, (target, temp)) in self.items.iter_mut().enumerate() {
            let path = target.path.as_path();
            let file = temp.file();
            let mut w = BufWriter::new(&mut *file);
            fill(i, path, &mut w)?;
            w.flush().map_err(io_err(path))?;
            drop(w);
            // Durable before it becomes visible: a crash after the rename must not expose
            // a file whose data never reached the disk.
            file.sync_all().map_err(io_err(path))?;
        }
        let mut live = live();
        // Every temporary still in place before the first rename, so that (short of a
        // crash) either all outputs change or none do.
        for (target, temp) in &mut self.items {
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
        for k in 0..self.items.len() {
            let (target, temp) = &mut self.items[k];
            let file = temp.file.take().expect("live temporary");
            let tmp_path = file.path().to_path_buf();
            let result = file.persist(&target.file);
            live.retain(|p| p != &tmp_path);
            if let Err(e) = result {
                // A rename that fails after others succeeded (the target replaced by a
                // directory meanwhile, say): the outputs this set created are taken back,
                // so a tile is never left without its sidecar. One that replaced an
                // older file stays, its old content being gone.
                for (done, _) in &self.items[..k] {
                    if done.id.is_none() {
                        let _ = std::fs::remove_file(&done.file);
                        COMMITTED.fetch_sub(1, Ordering::SeqCst);
                    }
                }
                return Err(io_err(&self.items[k].0.path)(e.error));
            }
            COMMITTED.fetch_add(1, Ordering::SeqCst);
        }
        Ok(())
    }
}

/// Writes `path` atomically through the guard: checked against `inputs` as [`check`]
/// does, `fill` writes the whole content to a temporary file beside it, which replaces
/// `path` only when `fill` and the flush succeeded.
pub fn write_file<F>(path: &Path, inputs: &[&Path], fill: F) -> Result<(), ImageError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let mut fill = Some(fill);
    OutputSet::prepare(&[path], inputs)?
        .commit_with(|_, path, w| (fill.take().expect("one output"))(w).map_err(io_err(path)))
}

/// Creates the output directory `dir` (and its parents) if it is missing, before the
/// work whose files go there; refuses a path that is there and not a directory.
pub fn create_dir(dir: &Path) -> Result<(), ImageError> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(refused(dir, "is not a directory")),
        Err(_) => std::fs::create_dir_all(dir)
            .map_err(|e| refused(dir, format!("cannot create the directory: {}", plain(e)))),
    }
}
