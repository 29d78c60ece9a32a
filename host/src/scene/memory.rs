//! Whether a scene fits in memory, asked before its spheres are allocated: an allocation
//! that fails aborts the process, so a scene too big for the machine must be refused
//! while it can still be refused with a message. The memory left is the CPU backend's
//! figure ([`crate::backend::memory::available`]).

/// What a command holds for each sphere of its scene: the f64 spheres, their f32 copy
/// (`GpuScene`), the bounding-volume hierarchy with its reordered copy of the spheres,
/// and the plan's per-sphere tables, with a margin. cli_scene_memory.rs checks that the
/// peaks of `strata info` and `strata render --backend cpu` stay below it.
pub const BYTES_PER_SPHERE: u64 = 512;

/// "1.5 GB" for a message.
pub fn show_bytes(b: u64) -> String {
    let b = b as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", (b / 1e6).max(1.0))
    }
}
