//! Names the key behind a TOML/serde error. toml reports where in the text an error is
//! (a byte span) but not which key, so we re-parse the document with spans and walk down
//! to the innermost key whose key or value contains the error's position.

use std::ops::Range;

use toml::de::{DeTable, DeValue};

/// The dotted path (`sphere[3].radius`, `camera.up[1]`) of the innermost key or array
/// element containing byte `pos`, or None when the text does not parse or nothing does.
pub fn key_at(text: &str, pos: usize) -> Option<String> {
    let root = DeTable::parse(text).ok()?;
    let mut path = String::new();
    walk_table(root.get_ref(), pos, &mut path);
    (!path.is_empty()).then_some(path)
}

fn contains(span: Range<usize>, pos: usize) -> bool {
    span.contains(&pos) || (span.is_empty() && span.start == pos)
}

fn walk_table(table: &DeTable<'_>, pos: usize, path: &mut String) {
    for (key, value) in table {
        if contains(key.span(), pos) || contains(value.span(), pos) {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(key.get_ref());
            walk_value(value.get_ref(), pos, path);
            return;
        }
    }
}

fn walk_value(value: &DeValue<'_>, pos: usize, path: &mut String) {
    match value {
        DeValue::Table(t) => walk_table(t, pos, path),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                if contains(item.span(), pos) {
                    path.push_str(&format!("[{i}]"));
                    walk_value(item.get_ref(), pos, path);
                    return;
                }
            }
        }
        _ => {}
    }
}

/// 1-based line and column of byte `pos` (columns in characters).
pub fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = &text[..floor_char_boundary(text, pos)];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

fn floor_char_boundary(text: &str, mut pos: usize) -> usize {
    while !text.is_char_boundary(pos) {
        pos -= 1;
    }
    pos
}
