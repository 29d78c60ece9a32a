//! The memory this process may still allocate, for the CPU backend's tile plan (the GPU
//! backends ask their device instead): the least of the machine's available memory, the
//! cgroup's room (v2 or v1) and the address space left under RLIMIT_AS (`ulimit -v`).
//! STRATA_CPU_MEMORY_LIMIT=BYTES stands in for all of them (tests of the tile split).
//!
//! Where a source cannot be read (another OS, no /proc) it is left out; with none left the
//! plan is unbounded, and a failed allocation is still an error (try_reserve), not an
//! abort.

use std::fmt;

/// Bytes the process may still allocate, and where the figure comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Available {
    pub bytes: u64,
    pub source: &'static str,
}

impl fmt::Display for Available {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} bytes available ({})", self.bytes, self.source)
    }
}

/// The variable that overrides every measured source.
pub const LIMIT_VAR: &str = "STRATA_CPU_MEMORY_LIMIT";

/// The tightest of the sources, or None when none could be read.
pub fn available() -> Option<Available> {
    if let Some(bytes) = std::env::var(LIMIT_VAR)
        .ok()
        .and_then(|v| v.trim().parse().ok())
    {
        return Some(Available {
            bytes,
            source: LIMIT_VAR,
        });
    }
    [
        mem_available().map(|b| (b, "MemAvailable in /proc/meminfo")),
        cgroup_v2().map(|b| (b, "the cgroup's memory.max")),
        cgroup_v1().map(|b| (b, "the cgroup's memory.limit_in_bytes")),
        address_space().map(|b| (b, "RLIMIT_AS, ulimit -v")),
    ]
    .into_iter()
    .flatten()
    .min_by_key(|&(b, _)| b)
    .map(|(bytes, source)| Available { bytes, source })
}

/// A `Key:   N kB` line of a /proc file, in bytes.
fn proc_kb(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line[key.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

fn read_u64(path: &str) -> Option<u64> {
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

fn mem_available() -> Option<u64> {
    proc_kb(
        &std::fs::read_to_string("/proc/meminfo").ok()?,
        "MemAvailable:",
    )
}

/// memory.max - memory.current of this process's cgroup ("max": no limit).
fn cgroup_v2() -> Option<u64> {
    let cgroups = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let path = cgroups.lines().find_map(|l| l.strip_prefix("0::"))?;
    let dir = format!("/sys/fs/cgroup{}", path.trim_end_matches('/'));
    let max = read_u64(&format!("{dir}/memory.max"))?;
    let current = read_u64(&format!("{dir}/memory.current")).unwrap_or(0);
    Some(max.saturating_sub(current))
}

/// limit_in_bytes - usage_in_bytes of the v1 memory controller (an unlimited cgroup
/// reports a limit near 2^63, which the other sources then undercut).
fn cgroup_v1() -> Option<u64> {
    let limit = read_u64("/sys/fs/cgroup/memory/memory.limit_in_bytes")?;
    let usage = read_u64("/sys/fs/cgroup/memory/memory.usage_in_bytes").unwrap_or(0);
    Some(limit.saturating_sub(usage))
}

/// RLIMIT_AS less the address space already mapped (VmSize).
#[cfg(unix)]
fn address_space() -> Option<u64> {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes the struct it is given and nothing else.
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut lim) } != 0
        || lim.rlim_cur == libc::RLIM_INFINITY
    {
        return None;
    }
    let used = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| proc_kb(&s, "VmSize:"))
        .unwrap_or(0);
    // rlim_t is u64 on Linux but not on every unix.
    #[allow(clippy::unnecessary_cast)]
    let limit = lim.rlim_cur as u64;
    Some(limit.saturating_sub(used))
}

#[cfg(not(unix))]
fn address_space() -> Option<u64> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proc_lines_parse() {
        let text = "MemTotal:       16384 kB\nMemAvailable:    2048 kB\n";
        assert_eq!(proc_kb(text, "MemAvailable:"), Some(2048 * 1024));
        assert_eq!(proc_kb(text, "VmSize:"), None);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn linux_reports_some_memory() {
        let a = mem_available().expect("/proc/meminfo has MemAvailable");
        assert!(a > 0);
    }
}
