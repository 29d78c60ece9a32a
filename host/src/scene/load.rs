//! TOML scene files (SPEC "Scene file"): read, parse into [`raw`](super::raw) shapes,
//! then [`validate`](super::validate) every rule into a [`Scene`].
//!
//! Every error names the file, the key (with the sphere or light index, 0-based, as in
//! `Scene::spheres`) and the rule broken:
//! `scenes/x.toml: sphere[3].radius = -1: must be > 0`.

use std::fmt;
use std::path::{Path, PathBuf};

use super::locate::{key_at, line_col};
use super::memory::show_bytes;
use super::path::CameraPath;
use super::raw::RawScene;
use super::stream::{self, Source};
use super::validate::{integer_range, validate_with_path};
use super::Scene;
use crate::backend::memory::Available;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read. The OS error is part of the message rather than a
    /// `source`, so that printing the error chain does not say it twice.
    #[error("{}: {error}", .path.display())]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    /// A key is missing, unknown, of the wrong type or breaks a rule of SPEC.md. `line`
    /// is known for errors found while parsing (the validated values carry no spans).
    #[error("{file}: {key}{}: {rule}{}", Value(.value), Line(.line))]
    Invalid {
        file: String,
        key: String,
        /// The offending value as written or as read, when there is one.
        value: Option<String>,
        rule: String,
        line: Option<usize>,
    },
    /// Its spheres would not fit in the memory left (refused before they are allocated).
    #[error(
        "{file}: {spheres} spheres need about {} of memory to load and render, and {} is \
         left ({}): free memory, raise the limit or use a smaller scene",
        show_bytes(*.need),
        show_bytes(.room.bytes),
        .room.source
    )]
    TooBig {
        file: String,
        spheres: u64,
        need: u64,
        room: Available,
    },
    /// Not TOML at all (or a duplicate key): only the place can be named.
    #[error("{file}: line {line}, column {column}: {message}")]
    Syntax {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
}

struct Value<'a>(&'a Option<String>);

impl fmt::Display for Value<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(v) => write!(f, " = {v}"),
            None => Ok(()),
        }
    }
}

struct Line<'a>(&'a Option<usize>);

impl fmt::Display for Line<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(l) => write!(f, " (line {l})"),
            None => Ok(()),
        }
    }
}

/// Files up to this size whose streamed load fails are parsed again whole, so that their
/// message is exactly the whole-file parse's (whose memory is many times the file's).
const WHOLE_PARSE_MAX_BYTES: usize = 4 << 20;

/// Reads and validates the scene at `path`; messages name the path as given.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    load_with_path(path).map(|(scene, _)| scene)
}

/// Parses and validates scene text; `name` is the file name used in messages.
pub fn parse(text: &str, name: &str) -> Result<Scene, SceneError> {
    parse_with_path(text, name).map(|(scene, _)| scene)
}

/// [`load`], with the scene's camera path (empty when it has no `[[camera.key]]`).
pub fn load_with_path(path: &Path) -> Result<(Scene, CameraPath), SceneError> {
    let name = path.display().to_string();
    stream::load(Source::File(path), &name).or_else(|e| match e {
        SceneError::Invalid { .. } | SceneError::Syntax { .. } => match std::fs::metadata(path) {
            Ok(m) if m.len() <= WHOLE_PARSE_MAX_BYTES as u64 => {
                let text = std::fs::read_to_string(path).map_err(|error| SceneError::Read {
                    path: path.to_path_buf(),
                    error,
                })?;
                parse_whole(&text, &name)
            }
            _ => Err(e),
        },
        e => Err(e),
    })
}

/// [`parse`], with the scene's camera path.
pub fn parse_with_path(text: &str, name: &str) -> Result<(Scene, CameraPath), SceneError> {
    stream::load(Source::Text(text), name).or_else(|e| match e {
        SceneError::Invalid { .. } | SceneError::Syntax { .. }
            if text.len() <= WHOLE_PARSE_MAX_BYTES =>
        {
            parse_whole(text, name)
        }
        e => Err(e),
    })
}

/// The streamed load alone, without the whole-file parse that small files get on an
/// error: the messages of a file over 4 MiB.
pub fn parse_streamed(text: &str, name: &str) -> Result<(Scene, CameraPath), SceneError> {
    stream::load(Source::Text(text), name)
}

/// The whole text through toml at once: the reference for the streamed load's values
/// and messages.
pub fn parse_whole(text: &str, name: &str) -> Result<(Scene, CameraPath), SceneError> {
    let raw: RawScene = toml::from_str(text).map_err(|e| toml_error(text, name, &e))?;
    validate_with_path(&raw, name)
}

/// Turns toml's error (a message and a span) into one that names the key.
pub(super) fn toml_error(text: &str, file: &str, e: &toml::de::Error) -> SceneError {
    let pos = e.span().map_or(0, |s| s.start);
    let (line, column) = line_col(text, pos);
    let located = if e.span().is_some() {
        key_at(text, pos)
    } else {
        None
    };
    let syntax = || SceneError::Syntax {
        file: file.to_string(),
        line,
        column,
        message: match e.span() {
            // toml points at the repeated key but does not name it.
            Some(s) if e.message().trim() == "duplicate key" => {
                format!("duplicate key `{}`", snippet(&text[s]))
            }
            _ => e.message().trim().to_string(),
        },
    };
    let join = |field: &str| match &located {
        Some(k) if k == field || k.ends_with(&format!(".{field}")) => k.clone(),
        Some(k) => format!("{k}.{field}"),
        None => field.to_string(),
    };
    let message = e.message().trim();
    // A missing field is reported at its table's header, an unknown one at the key itself
    // (which `join` then does not repeat); at the top level there may be no span at all.
    let (key, rule, value) = if let Some(field) = quoted_after(message, "missing field ") {
        (join(&field), "missing required key".to_string(), None)
    } else if let Some(field) = quoted_after(message, "unknown field ") {
        let expected = message
            .split_once(", expected ")
            .map(|(_, rest)| {
                rest.strip_prefix("one of ")
                    .unwrap_or(rest)
                    .replace('`', "")
            })
            .map(|list| format!(" (expected {list})"))
            .unwrap_or_default();
        (join(&field), format!("unknown key{expected}"), None)
    } else if let (Some(key), Some(expected)) = (&located, integer_past_i64(message)) {
        // serde's words for it are "invalid type: integer, expected i64".
        let value = e.span().map(|s| snippet(&text[s]));
        let rule = match integer_range(key) {
            Some((lo, hi)) => format!("must be in {lo}..={hi}"),
            None if expected == "f64" => format!(
                "is past the range of a TOML integer (64 bits): write it as a float ({}.0)",
                value.as_deref().unwrap_or("1e20")
            ),
            None => "is out of range".to_string(),
        };
        (key.clone(), rule, value)
    } else if let (Some(key), Some(rest)) = (&located, message.strip_prefix("invalid type: ")) {
        let (found, expected) = rest.split_once(", expected ").unwrap_or((rest, "?"));
        // A table's span is its `[header]`, which is no value to show.
        let value = e
            .span()
            .filter(|_| found_type(found) != "a table")
            .map(|s| snippet(&text[s]));
        (
            key.clone(),
            format!(
                "must be {}, not {}",
                plain_type(key, expected),
                found_type(found)
            ),
            value,
        )
    } else if let Some(key) = &located {
        (
            key.clone(),
            message.to_string(),
            e.span().map(|s| snippet(&text[s])),
        )
    } else {
        return syntax();
    };
    SceneError::Invalid {
        file: file.to_string(),
        key,
        value,
        rule,
        // Without a span toml points nowhere, and "line 1" would mislead.
        line: e.span().filter(|s| !s.is_empty()).map(|_| line),
    }
}

/// `name` in "prefix`name`...".
fn quoted_after(message: &str, prefix: &str) -> Option<String> {
    let rest = message.strip_prefix(prefix)?.strip_prefix('`')?;
    Some(rest.split('`').next()?.to_string())
}

/// What serde expected of an integer too big for i64 ("" where it does not say), from
/// toml's "integer number overflowed" (past u128) or serde's refusal of an i128, u128 or
/// u64 value.
fn integer_past_i64(message: &str) -> Option<&str> {
    if message == "integer number overflowed" {
        return Some("");
    }
    let (wide, rest) = match message.strip_prefix("invalid type: integer `") {
        Some(rest) => (true, rest),
        None => (false, message.strip_prefix("invalid value: integer `")?),
    };
    let (_, rest) = rest.split_once('`')?;
    let rest = if wide {
        rest.strip_prefix(" as i128")
            .or_else(|| rest.strip_prefix(" as u128"))?
    } else {
        rest
    };
    rest.strip_prefix(", expected ")
}

/// serde's names for our raw types, in the words of the scene format.
fn plain_type<'a>(key: &str, expected: &'a str) -> std::borrow::Cow<'a, str> {
    // The arrays of tables: a `[light]` where `[[light]]` was meant is "a table".
    let tables = ["light", "sphere", "camera.key"];
    if expected == "a sequence" && tables.contains(&key) {
        return format!("an array of tables ([[{key}]])").into();
    }
    match expected {
        "f64" => "a number",
        "i64" => "an integer",
        "a sequence" => "an array of 3 numbers",
        e if e.starts_with("struct ") => "a table",
        e => e,
    }
    .into()
}

/// serde's "string \"x\"" / "floating point `1.5`" without the value (shown separately).
fn found_type(found: &str) -> &str {
    let kind = found.split([' ', '`', '"']).next().unwrap_or(found);
    match kind {
        "floating" => "a float",
        "integer" => "an integer",
        "string" => "a string",
        "boolean" => "a boolean",
        "sequence" => "an array",
        "map" => "a table",
        _ => found,
    }
}

/// The offending text, on one line and short enough for a message.
fn snippet(s: &str) -> String {
    let s = s.trim();
    let first = s.lines().next().unwrap_or("");
    if first.chars().count() > 40 || first.len() < s.len() {
        format!("{}...", first.chars().take(40).collect::<String>())
    } else {
        first.to_string()
    }
}
