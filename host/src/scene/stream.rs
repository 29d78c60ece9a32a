//! Scene files read a table at a time, in memory proportional to their spheres.
//!
//! toml builds a document tree of the whole text before it deserialises (into typed
//! structs too), some KiB for each `[[sphere]]` table, so a file of millions of spheres
//! would need many times its size. Here the text is read line by line and split at its
//! table headers: each `[[sphere]]` table is parsed on its own (as a one-sphere file, so
//! toml's messages stay those of the whole file once the index and line are put back),
//! validated into a [`Sphere`] and dropped (a batch of tables at a time, on rayon's
//! threads, in file order); the rest, the head (`[image]`, `[camera]`, `[render]`,
//! `[[light]]`, `[[camera.key]]`), is parsed as one document at the end.
//!
//! Why the split gives the whole file's values: in TOML a line that starts with `[` (after
//! blanks) is a table header unless it continues an array, inline table or string left
//! open above it, and then the piece that ends above it does not parse. So every piece
//! parses only where the headers are where the split put them. A `sphere` key in the head
//! beside `[[sphere]]` tables (`[sphere.x]`, an inline `sphere = [...]`) is an error, as
//! it is in the whole file.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use super::load::{toml_error, SceneError};
use super::memory::BYTES_PER_SPHERE;
use super::path::CameraPath;
use super::raw::{RawScene, RawSphereTable};
use super::validate::{no_spheres, sphere, validate_head};
use super::{Scene, Sphere};
use crate::backend::memory::available;

/// Where a scene's text comes from.
#[derive(Clone, Copy)]
pub enum Source<'a> {
    Text(&'a str),
    File(&'a Path),
}

enum Lines<'a> {
    Text(std::str::SplitInclusive<'a, char>),
    File(BufReader<File>),
}

impl<'a> Lines<'a> {
    fn open(src: Source<'a>) -> std::io::Result<Self> {
        Ok(match src {
            Source::Text(t) => Lines::Text(t.split_inclusive('\n')),
            Source::File(p) => Lines::File(BufReader::with_capacity(1 << 16, File::open(p)?)),
        })
    }

    /// The next line, with its line end, into `buf` (cleared first); false at the end.
    fn next(&mut self, buf: &mut String) -> std::io::Result<bool> {
        buf.clear();
        match self {
            Lines::Text(it) => Ok(it.next().map(|l| buf.push_str(l)).is_some()),
            Lines::File(r) => Ok(r.read_line(buf)? > 0),
        }
    }

    /// [`next`](Self::next) as bytes, unchecked for UTF-8 (the counting pass).
    fn next_bytes(&mut self, buf: &mut Vec<u8>) -> std::io::Result<bool> {
        buf.clear();
        match self {
            Lines::Text(it) => Ok(it
                .next()
                .map(|l| buf.extend_from_slice(l.as_bytes()))
                .is_some()),
            Lines::File(r) => Ok(r.read_until(b'\n', buf)? > 0),
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// `[[sphere]]`, with blanks and a comment allowed where TOML allows them.
    Sphere,
    /// Any other table header.
    Header,
    /// A key, a comment, a blank line or the rest of a value.
    Other,
}

fn kind(line: &[u8], first: bool) -> Kind {
    let blank = |c: &u8| *c == b' ' || *c == b'\t';
    let trim = |s: &[u8]| -> usize { s.iter().take_while(|c| blank(c)).count() };
    // toml skips a byte-order mark at the start of a document, and only there.
    let line = match line.strip_prefix(b"\xEF\xBB\xBF") {
        Some(rest) if first => rest,
        _ => line,
    };
    let t = &line[trim(line)..];
    if !t.starts_with(b"[") {
        return Kind::Other;
    }
    let sphere = t.strip_prefix(b"[[").and_then(|r| {
        let r = r[trim(r)..].strip_prefix(b"sphere")?;
        let r = r[trim(r)..].strip_prefix(b"]]")?;
        let r = &r[trim(r)..];
        (r.is_empty() || r.starts_with(b"#") || r == b"\n" || r == b"\r\n").then_some(())
    });
    if sphere.is_some() {
        Kind::Sphere
    } else {
        Kind::Header
    }
}

/// How an error ranks against another found in the same file, as the whole-file parse
/// would report them: TOML errors first (syntax before types), in file order, then the
/// head's rules, then the spheres'.
type Rank = (u8, usize);

/// `[[sphere]]` tables parsed together, on rayon's threads.
const BATCH: usize = 4096;

struct Split<'f> {
    file: &'f str,
    head: String,
    /// (first line in `head`, its line in the file) for each run of head lines.
    runs: Vec<(usize, usize)>,
    head_lines: usize,
    /// The texts of the `[[sphere]]` tables gathered for the next batch (the first
    /// `used`; the rest are kept for their allocations), with their index and line.
    chunks: Vec<String>,
    at: Vec<(usize, usize)>,
    used: usize,
    in_sphere: bool,
    index: usize,
    spheres: Vec<Sphere>,
    error: Option<(Rank, SceneError)>,
}

impl Split<'_> {
    fn push_head(&mut self, line: &str, at: usize) {
        match self.runs.last() {
            Some(&(h, f)) if f + (self.head_lines + 1 - h) == at => {}
            _ => self.runs.push((self.head_lines + 1, at)),
        }
        self.head.push_str(line);
        self.head_lines += 1;
    }

    fn head_to_file(&self, line: usize) -> usize {
        match self.runs.iter().rev().find(|&&(h, _)| h <= line) {
            Some(&(h, f)) => f + (line - h),
            None => line,
        }
    }

    fn record(&mut self, rank: Rank, e: SceneError) {
        if self.error.as_ref().is_none_or(|(r, _)| rank < *r) {
            self.error = Some((rank, e));
        }
    }

    /// Starts the `[[sphere]]` table whose header is `line`, line `at` of the file.
    fn start_chunk(&mut self, line: &str, at: usize) {
        if self.used == BATCH {
            self.flush();
        }
        self.in_sphere = true;
        let i = self.index;
        self.index += 1;
        // After an error only the head is still needed, to rank its errors before it.
        if self.error.is_some() {
            return;
        }
        if self.used == self.chunks.len() {
            self.chunks.push(String::new());
        }
        self.chunks[self.used].clear();
        self.chunks[self.used].push_str(line);
        self.at.push((i, at));
        self.used += 1;
    }

    fn push_chunk(&mut self, line: &str) {
        if self.error.is_none() {
            self.chunks[self.used - 1].push_str(line);
        }
    }

    /// Parses and validates the gathered `[[sphere]]` tables, keeping the first error.
    fn flush(&mut self) {
        use rayon::prelude::*;
        let file = self.file;
        let results: Vec<_> = self.chunks[..self.used]
            .par_iter()
            .zip(&self.at)
            .map(|(text, &(i, at))| parse_sphere(file, text, i, at))
            .collect();
        self.used = 0;
        self.at.clear();
        for r in results {
            match r {
                Ok(s) => self.spheres.push(s),
                Err(b) => {
                    let (rank, e) = *b;
                    self.record(rank, e);
                    return;
                }
            }
        }
    }
}

/// The `[[sphere]]` table `text`, sphere `i` at line `at` of the file, parsed and checked.
fn parse_sphere(
    file: &str,
    text: &str,
    i: usize,
    at: usize,
) -> Result<Sphere, Box<(Rank, SceneError)>> {
    match toml::from_str::<RawSphereTable>(text) {
        Err(e) => {
            let e = toml_error(text, file, &e);
            let e = relabel(e, i, &|l| l + at - 1);
            Err(Box::new((toml_rank(&e), e)))
        }
        Ok(t) => sphere(file, i, &t.sphere[0]).map_err(|e| Box::new(((3, 0), e))),
    }
}

fn toml_rank(e: &SceneError) -> Rank {
    match e {
        SceneError::Syntax { line, .. } => (0, *line),
        SceneError::Invalid { line, .. } => (1, line.unwrap_or(0)),
        _ => (1, 0),
    }
}

/// `e` with `sphere[0]` renamed `sphere[i]` and its line moved by `line`.
fn relabel(e: SceneError, i: usize, line: &dyn Fn(usize) -> usize) -> SceneError {
    match e {
        SceneError::Syntax {
            file,
            line: l,
            column,
            message,
        } => SceneError::Syntax {
            file,
            line: line(l),
            column,
            message,
        },
        SceneError::Invalid {
            file,
            key,
            value,
            rule,
            line: l,
        } => SceneError::Invalid {
            file,
            key: match key.strip_prefix("sphere[0]") {
                Some(rest) => format!("sphere[{i}]{rest}"),
                None => key,
            },
            value,
            rule,
            line: l.map(line),
        },
        e => e,
    }
}

/// Loads the scene of `src`, named `file` in messages. The first error found is
/// returned, ranked as the whole-file parse would rank it (see [`Rank`]).
pub fn load(src: Source<'_>, file: &str) -> Result<(Scene, CameraPath), SceneError> {
    let read = |error| match src {
        Source::File(p) => SceneError::Read {
            path: p.to_path_buf(),
            error,
        },
        Source::Text(_) => SceneError::Read {
            path: file.into(),
            error,
        },
    };
    // First pass: the number of spheres, to refuse a scene that cannot fit before any of
    // it is allocated, and to allocate the rest once.
    let mut lines = Lines::open(src).map_err(read)?;
    let mut bytes = Vec::new();
    let (mut count, mut first) = (0u64, true);
    while lines.next_bytes(&mut bytes).map_err(read)? {
        count += u64::from(kind(&bytes, first) == Kind::Sphere);
        first = false;
    }
    let need = count.saturating_mul(BYTES_PER_SPHERE);
    if let Some(room) = available().filter(|r| need > r.bytes) {
        return Err(SceneError::TooBig {
            file: file.to_string(),
            spheres: count,
            need,
            room,
        });
    }

    let mut split = Split {
        file,
        head: String::new(),
        runs: Vec::new(),
        head_lines: 0,
        chunks: Vec::new(),
        at: Vec::new(),
        used: 0,
        in_sphere: false,
        index: 0,
        spheres: Vec::with_capacity(count as usize),
        error: None,
    };
    let mut lines = Lines::open(src).map_err(read)?;
    let mut line = String::new();
    let mut at = 0;
    while lines.next(&mut line).map_err(read)? {
        at += 1;
        match kind(line.as_bytes(), at == 1) {
            Kind::Sphere => split.start_chunk(&line, at),
            Kind::Header => {
                split.in_sphere = false;
                split.push_head(&line, at);
            }
            Kind::Other if split.in_sphere => split.push_chunk(&line),
            Kind::Other => split.push_head(&line, at),
        }
    }
    split.flush();

    let head = match toml::from_str::<RawScene>(&split.head) {
        Err(e) => {
            let e = toml_error(&split.head, file, &e);
            let e = relabel(e, 0, &|l| split.head_to_file(l));
            Err((toml_rank(&e), e))
        }
        Ok(raw) if split.index > 0 && !raw.sphere.is_empty() => Err((
            (0, 0),
            SceneError::Invalid {
                file: file.to_string(),
                key: "sphere".into(),
                value: None,
                rule: "is written both as [[sphere]] tables and as a key of its own \
                       (duplicate key)"
                    .into(),
                line: None,
            },
        )),
        Ok(raw) => match validate_head(&raw, file) {
            Err(e) => Err(((2, 0), e)),
            Ok(v) => Ok((raw, v)),
        },
    };
    let (raw, (mut scene, path)) = match (head, split.error.take()) {
        (Ok(v), None) => v,
        (Ok(_), Some((_, e))) => return Err(e),
        (Err((_, e)), None) => return Err(e),
        (Err((r, e)), Some((first, other))) => return Err(if r < first { e } else { other }),
    };
    scene.spheres = if split.index > 0 {
        split.spheres
    } else if raw.sphere.is_empty() {
        return Err(no_spheres(file));
    } else {
        // Spheres written as an inline array in the head.
        raw.sphere
            .iter()
            .enumerate()
            .map(|(i, s)| sphere(file, i, s))
            .collect::<Result<_, _>>()?
    };
    Ok((scene, path))
}
