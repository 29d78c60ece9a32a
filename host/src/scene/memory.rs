//! Whether a scene fits in memory, asked before its spheres are allocated: an allocation
//! that fails aborts the process, so a scene too big for the machine must be refused
//! while it can still be refused with a message.

/// What a command holds for each sphere of its scene: the f64 spheres, their f32 copy
/// (`GpuScene`), the bounding-volume hierarchy with its reordered copy of the spheres,
/// and the plan's per-sphere tables, with a margin. cli_scene_memory.rs checks that the
/// peak of `strata info` and `strata render` stays below it.
pub const BYTES_PER_SPHERE: u64 = 1024;

/// The memory this process may still take, and what limits it.
#[derive(Clone, Copy, Debug)]
pub struct Room {
    pub bytes: u64,
    pub limit: &'static str,
}

/// The least of the machine's available memory (`MemAvailable` of /proc/meminfo), the
/// room under the cgroup's limit (`memory.max - memory.current`, cgroup v2) and the
/// address space left under RLIMIT_AS (`ulimit -v`); None where none of them is known.
pub fn room() -> Option<Room> {
    [meminfo(), cgroup(), address_space()]
        .into_iter()
        .flatten()
        .min_by_key(|r| r.bytes)
}

/// `key:   12345 kB` of a /proc file, in bytes.
fn proc_kib(file: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line[key.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kib * 1024)
}

fn meminfo() -> Option<Room> {
    Some(Room {
        bytes: proc_kib("/proc/meminfo", "MemAvailable:")?,
        limit: "MemAvailable in /proc/meminfo",
    })
}

fn cgroup() -> Option<Room> {
    let read = |f: &str| -> Option<u64> {
        std::fs::read_to_string(format!("/sys/fs/cgroup/{f}"))
            .ok()?
            .trim()
            .parse()
            .ok()
    };
    // "max" (no limit) does not parse, which is None: no room to report.
    let max = read("memory.max")?;
    let current = read("memory.current")?;
    Some(Room {
        bytes: max.saturating_sub(current),
        limit: "the cgroup's memory.max",
    })
}

#[cfg(unix)]
fn address_space() -> Option<Room> {
    // SAFETY: getrlimit fills the struct it is given; RLIMIT_AS is a valid resource.
    let mut r: libc::rlimit = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut r) } != 0 || r.rlim_cur == libc::RLIM_INFINITY
    {
        return None;
    }
    let used = proc_kib("/proc/self/status", "VmSize:").unwrap_or(0);
    Some(Room {
        bytes: (r.rlim_cur as u64).saturating_sub(used),
        limit: "the address-space limit (ulimit -v)",
    })
}

#[cfg(not(unix))]
fn address_space() -> Option<Room> {
    None
}

/// "1.5 GB" for a message.
pub fn show_bytes(b: u64) -> String {
    let b = b as f64;
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", (b / 1e6).max(1.0))
    }
}
