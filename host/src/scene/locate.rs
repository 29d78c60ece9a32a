//! Names the key behind a TOML/serde error. toml reports where in the text an error is
//! (a byte span) but not which key, so we re-parse the document with spans and walk down
//! to the innermost key whose key or value contains the error's position.

use std::ops::Range;

use toml::de::{DeTable, DeValue};

/// The dotted path (`sphere[3].radius`, `camera.up[1]`) of the innermost key or array
/// element containing byte `pos`, or None when the text does not parse or nothing does.
pub fn key_at(text: &str, pos: usize) -> Option<String> {
    let root = DeTable::parse(text).ok()?;
    find_in_table(root.get_ref(), pos)
}

fn contains(span: Range<usize>, pos: usize) -> bool {
    span.contains(&pos) || (span.is_empty() && span.start == pos)
}

// A table's own span is only its `[header]` (its keys lie elsewhere in the file), so we
// search every child before testing the spans of the key itself.
fn find_in_table(table: &DeTable<'_>, pos: usize) -> Option<String> {
    table.iter().find_map(|(key, value)| {
        let name = key.get_ref();
        if let Some(inner) = find_in_value(value.get_ref(), pos) {
            let sep = if inner.starts_with('[') { "" } else { "." };
            return Some(format!("{name}{sep}{inner}"));
        }
        (contains(key.span(), pos) || contains(value.span(), pos)).then(|| name.to_string())
    })
}

fn find_in_value(value: &DeValue<'_>, pos: usize) -> Option<String> {
    match value {
        DeValue::Table(t) => find_in_table(t, pos),
        DeValue::Array(items) => {
            items.iter().enumerate().find_map(|(i, item)| {
                match find_in_value(item.get_ref(), pos) {
                    Some(inner) if inner.starts_with('[') => Some(format!("[{i}]{inner}")),
                    Some(inner) => Some(format!("[{i}].{inner}")),
                    None => contains(item.span(), pos).then(|| format!("[{i}]")),
                }
            })
        }
        _ => None,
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
