//! Progress on a terminal (D14): the binary run with stderr on a pseudo-terminal, what it
//! drew there read back. A render's bar only moves forward and never shows 100% before
//! the work is done; `check` and `stress` show what runs now; none of it reaches a pipe.

mod common;

use std::fs::File;
use std::io::Read;
use std::os::fd::{FromRawFd, OwnedFd};
use std::process::{Command, Output, Stdio};

use common::cli::{p, root, strata};

/// A pseudo-terminal 120 columns wide: (the side we read, the side the child writes).
fn pty() -> (File, File) {
    // SAFETY: plain libc calls on descriptors this function owns; each result checked.
    unsafe {
        let master = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY);
        assert!(
            master >= 0,
            "posix_openpt: {}",
            std::io::Error::last_os_error()
        );
        assert_eq!(libc::grantpt(master), 0);
        assert_eq!(libc::unlockpt(master), 0);
        let name = libc::ptsname(master);
        assert!(!name.is_null());
        let slave = libc::open(name, libc::O_RDWR | libc::O_NOCTTY);
        assert!(slave >= 0, "open pts: {}", std::io::Error::last_os_error());
        let size = libc::winsize {
            ws_row: 40,
            ws_col: 120,
            ws_xpixel: 0,
            ws_ypixel: 0,
        };
        assert_eq!(libc::ioctl(master, libc::TIOCSWINSZ, &size), 0);
        (
            File::from(OwnedFd::from_raw_fd(master)),
            File::from(OwnedFd::from_raw_fd(slave)),
        )
    }
}

/// `strata ARGS...` from the checkout's root with stderr on a terminal; its output with
/// what the terminal received in place of stderr.
fn strata_on_terminal(args: &[&str]) -> (Output, String) {
    let (mut master, slave) = pty();
    let child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(args)
        .current_dir(root())
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .stdout(Stdio::piped())
        .stderr(Stdio::from(slave))
        .spawn()
        .unwrap();
    // The terminal is read while the child runs, so that it never blocks on a full one.
    let reader = std::thread::spawn(move || {
        let mut seen = Vec::new();
        let mut buf = [0u8; 4096];
        // Once the child (the last holder of the other side) exits, read fails with EIO.
        while let Ok(n) = master.read(&mut buf) {
            if n == 0 {
                break;
            }
            seen.extend_from_slice(&buf[..n]);
        }
        seen
    });
    let out = child.wait_with_output().unwrap();
    let seen = reader.join().unwrap();
    (out, strip_escapes(&String::from_utf8_lossy(&seen)))
}

/// `text` without terminal control sequences (ESC [ ... letter).
fn strip_escapes(text: &str) -> String {
    let mut out = String::new();
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c == '\x1b' {
            if chars.next() == Some('[') {
                for d in chars.by_ref() {
                    if d.is_ascii_alphabetic() {
                        break;
                    }
                }
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// Every "N%" the terminal showed, in order.
fn percentages(seen: &str) -> Vec<u32> {
    let bytes = seen.as_bytes();
    let mut out = Vec::new();
    for (i, &b) in bytes.iter().enumerate() {
        if b == b'%' {
            let digits: String = seen[..i]
                .chars()
                .rev()
                .take_while(|c| c.is_ascii_digit())
                .collect();
            if let Ok(v) = digits.chars().rev().collect::<String>().parse() {
                out.push(v);
            }
        }
    }
    out
}

#[test]
fn the_render_bar_only_moves_forward_from_the_first_finished_step() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("r.toml");
    let o = strata(&[
        "scene",
        "random",
        "--spheres",
        "20000",
        "--seed",
        "1",
        "-o",
        p(&scene),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.path().join("r.png");
    // 13 layers on the CPU, each reported as it finishes: seconds of work on any machine.
    let args = [
        "render",
        p(&scene),
        "--backend",
        "cpu",
        "--layout",
        "bvh",
        "--bounces",
        "12",
        "-o",
        p(&out),
    ];
    let (o, seen) = strata_on_terminal(&args);
    assert!(o.status.success(), "{seen}");
    let shown = percentages(&seen);
    assert!(
        shown.iter().any(|&v| v > 0 && v < 100),
        "no progress between 0% and 100% drawn: {seen:?}"
    );
    assert!(
        shown.windows(2).all(|w| w[0] <= w[1]),
        "the bar went back: {shown:?}"
    );
    assert!(seen.contains("rendering"), "{seen:?}");
    // The result line is there too, and nothing of the bar reaches a pipe.
    assert!(seen.contains("-> "), "{seen:?}");
    let piped = strata(&args);
    let err = String::from_utf8_lossy(&piped.stderr);
    assert!(!err.contains('%') && !err.contains("eta"), "{err}");
}

#[test]
fn check_and_stress_show_what_runs_on_a_terminal_only() {
    let check = ["check", "scenes/single.toml", "--layout", "bvh"];
    let (o, seen) = strata_on_terminal(&check);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{seen}");
    // The reference render is the first step, named while it runs.
    assert!(
        seen.contains("check scenes/single.toml") && seen.contains("done"),
        "{seen:?}"
    );
    // The report on stdout is whole lines, untouched by the bar.
    assert!(stdout
        .lines()
        .any(|l| l.starts_with("  reference: recursive f64")));
    assert!(!stdout.contains("done,"), "{stdout}");
    let piped = strata(&check);
    assert!(
        !String::from_utf8_lossy(&piped.stderr).contains("done,"),
        "{}",
        String::from_utf8_lossy(&piped.stderr)
    );

    let stress = [
        "stress",
        "scenes/stress",
        "--backend",
        "cpu",
        "--only",
        "walls_b64",
        "--precision",
        "f32",
    ];
    let (o, seen) = strata_on_terminal(&stress);
    assert!(o.status.success(), "{seen}");
    assert!(
        seen.contains("stress [") && seen.contains("walls_b64 on cpu"),
        "{seen:?}"
    );
    let piped = strata(&stress);
    assert!(!String::from_utf8_lossy(&piped.stderr).contains("stress ["));
}

#[test]
fn bench_shows_its_renders_on_a_terminal_only() {
    let bench = [
        "bench",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--algorithm",
        "layered",
        "--renders",
        "2",
        "--warmup",
        "0",
        "--reference-renders",
        "1",
    ];
    let (o, seen) = strata_on_terminal(&bench);
    assert!(o.status.success(), "{seen}");
    // "elapsed [bar] done/total label": the renders counted against all that are planned.
    let counted = seen
        .split("] ")
        .skip(1)
        .filter_map(|after| after.split_whitespace().next()?.split_once('/'))
        .filter_map(|(a, b)| Some((a.parse::<u64>().ok()?, b.parse::<u64>().ok()?)))
        .collect::<Vec<_>>();
    assert!(
        counted.iter().any(|&(done, total)| done < total) && seen.contains("00:00:"),
        "{seen:?}"
    );
    let piped = strata(&bench);
    assert!(!String::from_utf8_lossy(&piped.stderr).contains("00:00:"));
}
