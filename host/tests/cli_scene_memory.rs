//! Memory of loading a big scene, through the binary: the peak resident set of `strata
//! info` and `strata render --backend cpu` grows by at most `memory::BYTES_PER_SPHERE` a sphere (the figure the loader
//! checks against the memory left), and a scene that would not fit under the memory
//! left is refused with a message before it is allocated, never an abort. Each child's
//! own peak comes from wait4, so the children of other tests do not blur it.
#![cfg(target_os = "linux")]

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::process::{Command, Stdio};

use strata::scene::memory::BYTES_PER_SPHERE;

struct Run {
    code: Option<i32>,
    signal: Option<i32>,
    stderr: String,
    peak: u64,
}

/// Runs the binary with `args` (under an address-space limit of `limit` bytes if given)
/// and returns how it ended, its stderr and its own peak resident set in bytes.
// wait4 below reaps the child (std's wait would not give its rusage).
#[allow(clippy::zombie_processes)]
fn run(args: &[&str], limit: Option<u64>) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_strata"));
    cmd.args(args).stdout(Stdio::null()).stderr(Stdio::piped());
    if let Some(bytes) = limit {
        // SAFETY: setrlimit is async-signal-safe, and the closure touches nothing else.
        unsafe {
            cmd.pre_exec(move || {
                let r = libc::rlimit {
                    rlim_cur: bytes as libc::rlim_t,
                    rlim_max: bytes as libc::rlim_t,
                };
                if libc::setrlimit(libc::RLIMIT_AS, &r) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
    }
    let mut child = cmd.spawn().unwrap();
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    let mut status = 0;
    // SAFETY: wait4 fills the status and rusage it is given, for our own child (which
    // `child` never waits for after this).
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = child.id() as libc::pid_t;
    assert_eq!(unsafe { libc::wait4(pid, &mut status, 0, &mut usage) }, pid);
    Run {
        code: libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status)),
        signal: libc::WIFSIGNALED(status).then(|| libc::WTERMSIG(status)),
        stderr,
        // Linux reports KiB.
        peak: usage.ru_maxrss as u64 * 1024,
    }
}

const SPHERES: u64 = 200_000;

/// `strata scene random --spheres n` in `dir`: its path.
fn random_scene(dir: &std::path::Path, n: u64) -> String {
    let file = dir.join(format!("r{n}.toml")).to_str().unwrap().to_string();
    let n = n.to_string();
    let r = run(&["scene", "random", "--spheres", &n, "-o", &file], None);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    file
}

#[test]
fn info_and_render_peak_memory_grow_by_at_most_bytes_per_sphere() {
    let dir = tempfile::tempdir().unwrap();
    let file = random_scene(dir.path(), SPHERES);
    // The same image, camera and lights with one sphere: what does not grow with them.
    let single = &random_scene(dir.path(), 1);
    let small = run(&["info", single], None);
    assert_eq!(small.code, Some(0), "{}", small.stderr);
    let big = run(&["info", &file], None);
    assert_eq!(big.code, Some(0), "{}", big.stderr);
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    eprintln!(
        "peak RSS of info: 1 sphere {:.1} MiB, {SPHERES} spheres {:.1} MiB ({:.0} bytes a sphere)",
        mib(small.peak),
        mib(big.peak),
        (big.peak - small.peak.min(big.peak)) as f64 / SPHERES as f64
    );
    assert!(
        big.peak <= small.peak + SPHERES * BYTES_PER_SPHERE,
        "info of {SPHERES} spheres peaked at {} bytes, over {} + {SPHERES} x {BYTES_PER_SPHERE}",
        big.peak,
        small.peak
    );
    let png = dir.path().join("x.png");
    let png = png.to_str().unwrap();
    let render = |scene: &str| {
        let args = [
            "render",
            scene,
            "-o",
            png,
            "--backend",
            "cpu",
            "--layout",
            "bvh",
        ];
        let r = run(&[&args[..], &["--bounces", "1"]].concat(), None);
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        r.peak
    };
    let (small, big) = (render(single), render(&file));
    eprintln!(
        "peak RSS of render: 1 sphere {:.1} MiB, {SPHERES} spheres {:.1} MiB",
        mib(small),
        mib(big)
    );
    assert!(
        big <= small + SPHERES * BYTES_PER_SPHERE,
        "render of {SPHERES} spheres peaked at {big} bytes, over {small} + {SPHERES} x \
         {BYTES_PER_SPHERE}"
    );
}

#[test]
fn a_scene_that_does_not_fit_is_refused_before_it_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let file = random_scene(dir.path(), SPHERES);
    // The spheres' estimate as the whole address space: what the process maps already
    // leaves less than the estimate, so it is refused (the old loader aborted).
    let limit = SPHERES * BYTES_PER_SPHERE;
    let r = run(&["info", &file], Some(limit));
    assert_eq!(
        (r.code, r.signal),
        (Some(1), None),
        "not a clean refusal: {}",
        r.stderr
    );
    assert!(
        r.stderr.starts_with("strata: error: ")
            && r.stderr.contains(&format!("{SPHERES} spheres need about"))
            && r.stderr.contains("ulimit -v"),
        "{}",
        r.stderr
    );
    assert!(!r.stderr.contains("memory allocation"), "{}", r.stderr);
}
