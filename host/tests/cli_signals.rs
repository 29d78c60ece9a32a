//! A render ended by any terminating signal that can be caught removes its temporary
//! files and output locks, writes no output, says it was interrupted and exits with
//! 128 + the signal's number, as a shell reports a process the signal ended. A second
//! render into the outputs of a running one is refused.
#![cfg(unix)]

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::cli::{p, root};

/// paper51 at 2048x2048 through the recursive reference with many bounces: far longer
/// than the test needs to catch it mid-render.
fn slow_scene(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/paper51.toml")).unwrap();
    let text = text
        .replace("width = 512", "width = 2048")
        .replace("height = 512", "height = 2048")
        .replace("max_bounces = 3", "max_bounces = 40");
    let path = dir.join("slow.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn ours(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with(".strata-") || n.ends_with(".strata-lock"))
        .collect()
}

/// Starts the slow render into `png` and `pfm`; returns once its temporaries exist.
fn start_slow(dir: &Path, png: &Path, pfm: &Path) -> std::process::Child {
    let scene = slow_scene(dir);
    let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args([
            "render",
            p(&scene),
            "--algorithm",
            "recursive",
            "-o",
            p(png),
            "--float-out",
            p(pfm),
        ])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Both temporaries exist once the render has begun.
    let start = Instant::now();
    while ours(dir).iter().filter(|n| n.ends_with(".tmp")).count() < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temporaries appeared"
        );
        assert!(child.try_wait().unwrap().is_none(), "strata ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

fn interrupt(signal: &str, number: i32) {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("out.png");
    let pfm = dir.path().join("out.pfm");
    let child = start_slow(dir.path(), &png, &pfm);
    let kill = Command::new("kill")
        .args(["-s", signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(128 + number), "{signal}: {err}");
    assert!(
        err.contains(&format!("strata: interrupted by SIG{signal}")),
        "{signal}: {err}"
    );
    assert!(err.contains("no output was written"), "{signal}: {err}");
    assert!(
        ours(dir.path()).is_empty(),
        "{signal}: left {:?}",
        ours(dir.path())
    );
    assert!(
        !png.exists() && !pfm.exists(),
        "{signal}: an output was written"
    );
}

#[test]
fn every_terminating_signal_cleans_up() {
    for (name, number) in [
        ("INT", libc::SIGINT),
        ("TERM", libc::SIGTERM),
        ("HUP", libc::SIGHUP),
        ("PIPE", libc::SIGPIPE),
        ("USR1", libc::SIGUSR1),
        ("USR2", libc::SIGUSR2),
        ("ALRM", libc::SIGALRM),
        ("QUIT", libc::SIGQUIT),
    ] {
        interrupt(name, number);
    }
}

#[test]
fn a_second_render_into_the_same_outputs_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("out.png");
    let pfm = dir.path().join("out.pfm");
    let first = start_slow(dir.path(), &png, &pfm);
    // Another scene, the same float output.
    let other_png = dir.path().join("other.png");
    let second = common::cli::strata(&[
        "render",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "-o",
        p(&other_png),
        "--float-out",
        p(&pfm),
    ]);
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(
        err.contains("out.pfm: another strata process is writing this output"),
        "{err}"
    );
    assert!(!other_png.exists(), "the refused render wrote its PNG");
    Command::new("kill")
        .args(["-s", "TERM", &first.id().to_string()])
        .status()
        .unwrap();
    let out = first.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(128 + libc::SIGTERM));
    assert!(ours(dir.path()).is_empty(), "left {:?}", ours(dir.path()));
    // With the first writer gone, the same outputs are free.
    let third = common::cli::strata(&[
        "render",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "-o",
        p(&png),
        "--float-out",
        p(&pfm),
    ]);
    assert!(
        third.status.success(),
        "{}",
        String::from_utf8_lossy(&third.stderr)
    );
    assert!(png.exists() && pfm.exists());
    assert!(ours(dir.path()).is_empty(), "left {:?}", ours(dir.path()));
}
