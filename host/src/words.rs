//! Words of the messages strata prints.

/// "1 sphere", "2 spheres": a count with its noun in the number it takes.
pub fn plural(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("{n} {noun}")
    } else {
        format!("{n} {noun}s")
    }
}
