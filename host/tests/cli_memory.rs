//! Peak memory of `strata render` with 1000 bounces, measured: the resident set of the
//! child process (getrusage RUSAGE_CHILDREN, the largest of the children waited for).
//! Forward accumulation at 1000 bounces stays within a few MiB of 10 bounces; the stack
//! at 1000 bounces takes a layer per bounce more (which shows the measurement sees it).
//! One test in its own binary: no other child of this process may raise the figure.
#![cfg(target_os = "linux")]

use std::process::Command;

/// ru_maxrss of the children so far, in bytes (Linux reports KiB).
fn children_peak() -> u64 {
    // SAFETY: getrusage fills the struct it is given; RUSAGE_CHILDREN is a valid `who`.
    let mut r: libc::rusage = unsafe { std::mem::zeroed() };
    assert_eq!(unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut r) }, 0);
    r.ru_maxrss as u64 * 1024
}

fn render(scene: &str, out: &str, bounces: &str, accumulate: &str) -> u64 {
    let args = [
        "render",
        scene,
        "-o",
        out,
        "--backend",
        "cpu",
        "--bounces",
        bounces,
        "--accumulate",
        accumulate,
        // Every bounce traced: no cut-off of the layers that no longer show.
        "--tolerance",
        "0",
    ];
    let o = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    children_peak()
}

#[test]
fn forward_peak_memory_does_not_grow_with_bounces() {
    let dir = tempfile::tempdir().unwrap();
    let text = include_str!("../../scenes/extra/deep_256_b1000.toml")
        .replace("width = 256", "width = 64")
        .replace("height = 256", "height = 64");
    let scene = dir.path().join("deep.toml");
    std::fs::write(&scene, text).unwrap();
    let (scene, out) = (scene.to_str().unwrap(), dir.path().join("x.png"));
    let out = out.to_str().unwrap();
    // The peak is a running maximum: the smallest run first, then those that may grow it.
    let few = render(scene, out, "10", "forward");
    let many = render(scene, out, "1000", "forward");
    let stack = render(scene, out, "1000", "stack");
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    eprintln!(
        "peak RSS: forward b10 {:.1} MiB, forward b1000 {:.1} MiB, stack b1000 {:.1} MiB",
        mib(few),
        mib(many),
        mib(stack)
    );
    // 64x64 texels x 990 more layers = 62 MiB for the stack; forward adds none.
    assert!(
        many <= few + (4 << 20),
        "forward grew from {few} to {many} bytes"
    );
    assert!(
        stack >= many + (40 << 20),
        "the stack's 1000 layers did not show ({many} -> {stack} bytes)"
    );
}
