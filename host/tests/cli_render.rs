//! `strata render` end to end: the files it writes, and how it fails on bad input
//! (a message naming the cause, exit code 1, no panic, no output file left behind).

mod common;

use common::cli::{stderr, strata};

use std::path::Path;
use std::process::{Command, Output};

/// `strata render SCENE -o OUT EXTRA...`
fn render(scene: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["render", scene, "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    strata(&args)
}

/// Fails like a user would want: exit 1, one `strata: error:` line naming `cause`,
/// no panic, and `out` not created.
fn assert_fails(o: &Output, cause: &str, out: &Path) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains("strata: error:") && err.contains(cause),
        "expected {cause:?} in: {err}"
    );
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert!(!out.exists(), "{} was left behind", out.display());
}

#[test]
fn renders_png_and_pfm_that_agree_with_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let (png, pfm, refpfm) = (
        dir.path().join("a.png"),
        dir.path().join("a.pfm"),
        dir.path().join("r.pfm"),
    );
    let o = render(
        "scenes/single.toml",
        &png,
        &["--float-out", pfm.to_str().unwrap(), "--backend", "cpu"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r = render(
        "scenes/single.toml",
        &dir.path().join("r.png"),
        &[
            "--float-out",
            refpfm.to_str().unwrap(),
            "--algorithm",
            "recursive",
        ],
    );
    assert!(r.status.success(), "{}", stderr(&r));
    let a = strata::image_io::read(&pfm).unwrap();
    let b = strata::image_io::read(&refpfm).unwrap();
    let cmp = strata::metrics::Comparison::new(&a, &b).unwrap();
    assert!(cmp.within_1 >= 0.999, "{cmp}");
    let png = strata::image_io::read(&png).unwrap();
    assert_eq!((png.width, png.height), (a.width, a.height));
}

#[test]
fn missing_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = render("scenes/does-not-exist.toml", &out, &[]);
    assert_fails(&o, "scenes/does-not-exist.toml", &out);
}

#[test]
fn invalid_scene_names_key_and_rule() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/single.toml"
    ))
    .unwrap();
    let bad = text.replacen("radius = ", "radius = -", 1);
    assert_ne!(bad, text);
    std::fs::write(&scene, bad).unwrap();
    let out = dir.path().join("x.png");
    let o = render(scene.to_str().unwrap(), &out, &[]);
    assert_fails(&o, "sphere[0].radius", &out);
}

#[test]
fn bounces_out_of_range() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    // clap refuses it (exit 2) with the real range, not u32's.
    for bad in ["--bounces=1025", "--bounces=-1"] {
        let o = render("scenes/single.toml", &out, &[bad]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("is not in 0..=1024"), "{bad}: {err}");
        assert!(!err.contains("4294967295"), "{err}");
        assert!(!out.exists());
    }
}

#[test]
fn cpu_only_algorithm_refuses_a_gpu_backend() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = render(
        "scenes/single.toml",
        &out,
        &["--algorithm", "recursive", "--backend", "cuda"],
    );
    assert_fails(&o, "runs on the CPU only", &out);
}

#[test]
fn unwritable_output_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("no-such-dir").join("x.png");
    let o = render("scenes/single.toml", &out, &["--backend", "cpu"]);
    assert_fails(&o, "no-such-dir", &out);
}

#[test]
fn failed_render_keeps_the_previous_good_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    std::fs::write(&out, b"previous good file").unwrap();
    // Refused after the outputs are prepared: their temporaries must go too.
    let o = render(
        "scenes/single.toml",
        &out,
        &["--algorithm", "recursive", "--backend", "cuda"],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), b"previous good file");
    assert_eq!(listing(dir.path()), ["x.png"]);
}

/// The names in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

fn temporaries(dir: &Path) -> Vec<String> {
    listing(dir)
        .into_iter()
        .filter(|n| n.starts_with(".strata-") && n.ends_with(".tmp"))
        .collect()
}

fn copy_scene(dir: &Path, name: &str) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/single.toml"),
        &path,
    )
    .unwrap();
    path
}

/// Exit 1 with `cause` in the message, no panic, and nothing written.
fn assert_refused(o: &Output, cause: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains("strata: error:") && err.contains(cause),
        "expected {cause:?} in: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!err.contains(".strata-"), "names a temporary file: {err}");
}

#[test]
fn output_that_is_the_scene_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = copy_scene(dir.path(), "scene.toml");
    let before = std::fs::read(&scene).unwrap();
    let link = dir.path().join("link.png");
    std::os::unix::fs::symlink(&scene, &link).unwrap();
    let hard = dir.path().join("hard.pfm");
    std::fs::hard_link(&scene, &hard).unwrap();
    let s = scene.to_str().unwrap();
    for out in [&scene, &link, &hard] {
        let o = render(s, out, &["--backend", "cpu"]);
        assert_refused(&o, "is the input");
        let o = render(
            s,
            &dir.path().join("ok.png"),
            &["--backend", "cpu", "--float-out", out.to_str().unwrap()],
        );
        assert_refused(&o, "is the input");
    }
    assert_eq!(std::fs::read(&scene).unwrap(), before);
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(listing(dir.path()), ["hard.pfm", "link.png", "scene.toml"]);
}

#[test]
fn float_out_that_is_the_output_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.pfm");
    std::fs::write(&out, b"previous").unwrap();
    let link = dir.path().join("b.pfm");
    std::os::unix::fs::symlink("a.pfm", &link).unwrap();
    let dotted = dir.path().join(".").join("a.pfm");
    for other in [&out, &dotted, &link] {
        let o = render(
            "scenes/single.toml",
            &out,
            &["--backend", "cpu", "--float-out", other.to_str().unwrap()],
        );
        assert_refused(&o, "names the same file as the output");
    }
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");
    assert_eq!(listing(dir.path()), ["a.pfm", "b.pfm"]);
}

#[test]
fn symlink_output_writes_its_target_and_keeps_the_link() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.png");
    std::fs::write(&real, b"previous").unwrap();
    let link = dir.path().join("link.png");
    std::os::unix::fs::symlink("real.png", &link).unwrap();
    let o = render("scenes/single.toml", &link, &["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(std::fs::read_link(&link).unwrap(), Path::new("real.png"));
    let img = strata::image_io::read(&real).unwrap();
    assert_eq!((img.width, img.height), (128, 128));
    assert_eq!(listing(dir.path()), ["link.png", "real.png"]);

    // A link to nothing is refused, as cp refuses to write through a dangling link.
    let dangling = dir.path().join("dangling.png");
    std::os::unix::fs::symlink("missing.png", &dangling).unwrap();
    let o = render("scenes/single.toml", &dangling, &["--backend", "cpu"]);
    assert_refused(&o, "symbolic link");
    assert!(!dir.path().join("missing.png").exists());
}

#[test]
fn special_files_are_refused_and_left_as_they_are() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.png");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
    let o = render("scenes/single.toml", &fifo, &["--backend", "cpu"]);
    assert_refused(&o, "is a FIFO");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());

    let null = Path::new("/dev/null");
    let o = render("scenes/single.toml", null, &["--backend", "cpu"]);
    assert_refused(&o, "is a character device");
    let o = render(
        "scenes/single.toml",
        &dir.path().join("x.png"),
        &["--backend", "cpu", "--float-out", "/dev/null"],
    );
    assert_refused(&o, "is a character device");
    assert!(std::fs::metadata(null)
        .unwrap()
        .file_type()
        .is_char_device());
    assert_eq!(listing(dir.path()), ["fifo.png"]);
}

#[test]
fn directory_output_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    for out in [dir.path().to_path_buf(), dir.path().join(".")] {
        let o = render("scenes/single.toml", &out, &["--backend", "cpu"]);
        assert_refused(&o, "is a directory");
    }
    assert!(listing(dir.path()).is_empty());
}

#[test]
fn the_extension_names_the_format() {
    let dir = tempfile::tempdir().unwrap();
    for (name, cause) in [
        ("x.jpg", "not .jpg"),
        ("x", "no file extension"),
        ("x.PNG.tmp", "not .tmp"),
    ] {
        let o = render(
            "scenes/single.toml",
            &dir.path().join(name),
            &["--backend", "cpu"],
        );
        assert_refused(&o, cause);
    }
    let png = dir.path().join("x.png");
    let o = render(
        "scenes/single.toml",
        &png,
        &[
            "--backend",
            "cpu",
            "--float-out",
            dir.path().join("f.png").to_str().unwrap(),
        ],
    );
    assert_refused(&o, "name a .pfm or .exr file");
    assert!(listing(dir.path()).is_empty());

    // -o x.pfm writes a PFM, not PNG bytes under a .pfm name.
    let pfm = dir.path().join("x.pfm");
    let o = render("scenes/single.toml", &pfm, &["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(&pfm).unwrap().starts_with(b"PF\n128 128\n"));
}

#[test]
fn unwritable_float_out_fails_first_and_keeps_the_old_png() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("a.png");
    std::fs::write(&png, b"previous").unwrap();
    let bad = dir.path().join("missing").join("a.pfm");
    let o = render(
        "scenes/single.toml",
        &png,
        &["--backend", "cpu", "--float-out", bad.to_str().unwrap()],
    );
    assert_refused(&o, "missing");
    // One clean message, naming the user's path once, and no render line.
    let err = stderr(&o);
    assert_eq!(err.matches("os error").count(), 1, "{err}");
    assert!(!err.contains(" ms -> "), "rendered before failing: {err}");
    assert_eq!(std::fs::read(&png).unwrap(), b"previous");
    assert_eq!(listing(dir.path()), ["a.png"]);
}

#[test]
fn success_line_names_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let (png, pfm) = (dir.path().join("a.png"), dir.path().join("a.pfm"));
    let o = render(
        "scenes/single.toml",
        &png,
        &["--backend", "cpu", "--float-out", pfm.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let line = err.lines().last().unwrap();
    assert!(
        line.ends_with(&format!("-> {}, {}", png.display(), pfm.display())),
        "{err}"
    );
    assert!(line.contains("1 bounce,"), "{line}");
    // Not a terminal: no progress bar, only the result line after what the autos of the
    // layout and the pipeline chose.
    let chose: Vec<&str> = err.lines().take(2).collect();
    assert!(chose[0].starts_with("strata: --layout auto: "), "{err}");
    assert!(chose[1].starts_with("strata: --pipeline auto: "), "{err}");
    assert_eq!(err.lines().count(), 3, "{err}");
}

/// A scene that renders for many seconds with the single-threaded recursive reference.
fn slow_scene(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/paper51.toml"
    ))
    .unwrap();
    let slow = text.replacen("width = 512", "width = 2048", 1).replacen(
        "height = 512",
        "height = 2048",
        1,
    );
    assert_ne!(slow, text);
    let path = dir.join("slow.toml");
    std::fs::write(&path, slow).unwrap();
    path
}

#[test]
fn a_signal_during_the_render_leaves_the_old_outputs_and_no_temporaries() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let scene = slow_scene(dir.path());
    let (png, pfm) = (dir.path().join("a.png"), dir.path().join("a.pfm"));
    for (signal, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
        std::fs::write(&png, b"old png").unwrap();
        std::fs::write(&pfm, b"old pfm").unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
            .args([
                "render",
                scene.to_str().unwrap(),
                "-o",
                png.to_str().unwrap(),
            ])
            .args([
                "--float-out",
                pfm.to_str().unwrap(),
                "--algorithm",
                "recursive",
            ])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // The temporaries exist from before the render starts until the renames.
        let start = Instant::now();
        while temporaries(dir.path()).len() < 2 {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "no temporaries appeared"
            );
            assert!(child.try_wait().unwrap().is_none(), "strata ended early");
            std::thread::sleep(Duration::from_millis(20));
        }
        // SAFETY: signalling the child this test started.
        assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(code), "{}", stderr(&out));
        assert!(
            temporaries(dir.path()).is_empty(),
            "{:?}",
            listing(dir.path())
        );
        assert_eq!(std::fs::read(&png).unwrap(), b"old png");
        assert_eq!(std::fs::read(&pfm).unwrap(), b"old pfm");
    }
}

/// On a terminal, a long render draws a progress bar on stderr.
#[test]
fn progress_bar_on_a_terminal() {
    use std::io::Read;
    use std::os::fd::FromRawFd;
    let dir = tempfile::tempdir().unwrap();
    let (mut master, mut slave) = (0, 0);
    // SAFETY: out-pointers to two ints; no name, termios or window size.
    let rc = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            std::ptr::null_mut(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    assert_eq!(rc, 0, "openpty");
    // SAFETY: two fresh descriptors, each owned once from here on.
    let (mut master, slave) = unsafe {
        (
            std::fs::File::from_raw_fd(master),
            std::fs::File::from_raw_fd(slave),
        )
    };
    let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args([
            "render",
            "scenes/paper51.toml",
            "--backend",
            "cpu",
            "--bounces",
            "40",
        ])
        .arg("-o")
        .arg(dir.path().join("p.png"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .env("TERM", "xterm")
        .stderr(slave)
        .spawn()
        .unwrap();
    let reader = std::thread::spawn(move || {
        let mut seen = Vec::new();
        // Ends with EIO once strata, the last holder of the terminal, has exited.
        let _ = master.read_to_end(&mut seen);
        String::from_utf8_lossy(&seen).into_owned()
    });
    assert!(child.wait().unwrap().success());
    drop(child);
    let seen = reader.join().unwrap();
    assert!(seen.contains("rendering scenes/paper51.toml"), "{seen:?}");
    assert!(seen.contains('%'), "{seen:?}");
}

/// `--plan` prints the plan before the render; `--tolerance` cuts deep bounces and says
/// the bound it guarantees; a bad tolerance is refused by name.
#[test]
fn plan_and_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("m.png");
    let o = render(
        "scenes/mirrors.toml",
        &png,
        &["--backend", "cpu", "--bounces", "100", "--plan"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("plan layers         63 of 101"), "{err}");
    assert!(
        err.contains("63 of 101 layers traced (tolerance 1.961e-3"),
        "{err}"
    );
    let o = render(
        "scenes/mirrors.toml",
        &png,
        &["--backend", "cpu", "--bounces", "100", "--tolerance", "0"],
    );
    assert!(
        stderr(&o).contains("all 101 layers traced (exact)"),
        "{}",
        stderr(&o)
    );
    for bad in ["--tolerance=-1", "--tolerance=nan", "--tolerance=x"] {
        let o = render("scenes/single.toml", &png, &[bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(stderr(&o).contains("--tolerance"), "{}", stderr(&o));
    }
    // The reference algorithms trace every bounce on the CPU: the options are refused.
    for option in [
        &["--tolerance", "0.1"][..],
        &["--specialise", "off"],
        &["--plan"],
    ] {
        let mut args = vec!["--algorithm", "recursive"];
        args.extend_from_slice(option);
        let o = render("scenes/single.toml", &png, &args);
        assert_eq!(o.status.code(), Some(1), "{option:?}");
        assert!(
            stderr(&o).contains(&format!(
                "{} applies to --algorithm layered only",
                option[0]
            )),
            "{}",
            stderr(&o)
        );
    }
}

/// `--precision auto` on the walls says it chose f64, in the render line and the plan;
/// on paper51 it keeps f32.
#[test]
fn precision_auto_is_said() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w.png");
    let o = render(
        "scenes/stress/walls_b16.toml",
        &out,
        &["--backend", "cpu", "--precision", "auto", "--plan"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("plan precision      f64 (sphere test)"),
        "{err}"
    );
    let said = String::from_utf8_lossy(&o.stdout).to_string() + &err;
    assert!(
        said.contains("sphere test f64 (--precision auto)"),
        "{said}"
    );
    let o = render(
        "scenes/single.toml",
        &out,
        &["--backend", "cpu", "--precision", "auto", "--plan"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("plan precision      f32"),
        "{}",
        stderr(&o)
    );
}

/// The default `--pipeline auto` on a scene where it takes fused: said on stderr, and the
/// image is split's bit for bit (the fused bounce runs the same stage functions on the CPU
/// and the same WGSL on wgpu).
#[test]
fn the_default_pipeline_is_auto_and_renders_what_split_renders() {
    let dir = tempfile::tempdir().unwrap();
    for backend in ["cpu", "wgpu"] {
        let (auto, split) = (dir.path().join("auto.pfm"), dir.path().join("split.pfm"));
        let a = render("scenes/mirrors.toml", &auto, &["--backend", backend]);
        let err = stderr(&a);
        assert!(a.status.success(), "{backend} (lavapipe for wgpu): {err}");
        assert!(
            err.contains("strata: --pipeline auto: fused ("),
            "{backend}: {err}"
        );
        let s = render(
            "scenes/mirrors.toml",
            &split,
            &["--backend", backend, "--pipeline", "split"],
        );
        assert!(s.status.success(), "{}", stderr(&s));
        assert!(!stderr(&s).contains("--pipeline auto"), "{}", stderr(&s));
        assert!(
            std::fs::read(&auto).unwrap() == std::fs::read(&split).unwrap(),
            "{backend}: the auto (fused) image differs from split's"
        );
    }
}

/// With the bvh layout the CPU's auto keeps split (its fused bounce has no hierarchy
/// walk), and `--plan` names the choice and why.
#[test]
fn auto_pipeline_keeps_split_for_the_cpu_bvh_and_the_plan_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.pfm");
    let o = render(
        "scenes/mirrors.toml",
        &out,
        &["--backend", "cpu", "--layout", "bvh", "--plan"],
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("strata: --pipeline auto: split (the bvh layout on cpu"),
        "{err}"
    );
    assert!(err.contains("plan pipeline       split (auto: "), "{err}");
    let o = render("scenes/mirrors.toml", &out, &["--backend", "cpu", "--plan"]);
    assert!(
        stderr(&o).contains("plan pipeline       fused (auto: "),
        "{}",
        stderr(&o)
    );
}

/// `--compact auto` is the default: on the CPU it picks on for matte (9 layers), the plan
/// says so, and the image is the one of `--compact off`, bit for bit; named, it is said
/// on stderr, and it picks off for paper51 (4 layers).
#[test]
fn compact_auto_is_the_default_said_and_exact() {
    let dir = tempfile::tempdir().unwrap();
    let auto = dir.path().join("auto.pfm");
    let off = dir.path().join("off.pfm");
    let o = render("scenes/matte.toml", &auto, &["--backend", "cpu", "--plan"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("plan compact        on (auto: 9 layers >= 9 on the CPU)"),
        "{err}"
    );
    let o = render(
        "scenes/matte.toml",
        &off,
        &["--backend", "cpu", "--compact", "off"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("--compact auto"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&auto).unwrap(), std::fs::read(&off).unwrap());
    let o = render(
        "scenes/matte.toml",
        &auto,
        &["--backend", "cpu", "--compact", "auto"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("strata: --compact auto: on (9 layers >= 9 on the CPU)"),
        "{}",
        stderr(&o)
    );
    let args = ["--backend", "cpu", "--compact", "auto"];
    let o = render("scenes/paper51.toml", &auto, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("strata: --compact auto: off (4 layers < 9 on the CPU)"),
        "{}",
        stderr(&o)
    );
}

/// On wgpu (lavapipe here) `--compact auto` is off, and says so.
#[test]
fn compact_auto_is_off_on_wgpu() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w.png");
    let args = ["--backend", "wgpu", "--compact", "auto"];
    let o = render("scenes/mirrors.toml", &out, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("strata: --compact auto: off (measured slower on wgpu)"),
        "{}",
        stderr(&o)
    );
}

/// The PNG's 8-bit pixels as they are in the file.
fn png_bytes(path: &Path) -> Vec<u8> {
    image::open(path).unwrap().to_rgb8().into_raw()
}

/// `--encode srgb --exposure E` is the host's sRGB encoding of the linear image times
/// 2^E (on the CPU the same f32 function, so bit for bit), and the default, named or not,
/// is today's linear PNG.
#[test]
fn encode_and_exposure_shape_the_png() {
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name);
    let scene = "scenes/single.toml";
    let cpu = ["--backend", "cpu"];
    let o = render(scene, &at("lin.png"), &cpu);
    assert!(o.status.success(), "{}", stderr(&o));
    let named = [&cpu[..], &["--encode", "linear", "--exposure", "0"]].concat();
    let o = render(scene, &at("named.png"), &named);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_bytes(&at("lin.png")), png_bytes(&at("named.png")));

    let o = render(scene, &at("f.pfm"), &cpu);
    assert!(o.status.success(), "{}", stderr(&o));
    let srgb = [&cpu[..], &["--encode", "srgb", "--exposure", "1"]].concat();
    let o = render(scene, &at("s.png"), &srgb);
    assert!(o.status.success(), "{}", stderr(&o));
    let float = strata::image_io::read(&at("f.pfm")).unwrap();
    let p = strata_kernels::Params {
        encode: strata_kernels::ENCODE_SRGB,
        exposure: 2.0,
        ..Default::default()
    };
    let want: Vec<u8> = float
        .pixels
        .iter()
        .flat_map(|c| {
            let t = strata_kernels::stages::encode::encode(&p, [c[0], c[1], c[2], 1.0]);
            [t[0], t[1], t[2]].map(strata::image_io::to_u8)
        })
        .collect();
    let got = png_bytes(&at("s.png"));
    assert_eq!(got, want);
    assert_ne!(got, png_bytes(&at("lin.png")));
}

/// Where no 8-bit image is written, the encoding options are refused by name.
#[test]
fn encode_is_refused_without_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let pfm = dir.path().join("a.pfm");
    let o = render("scenes/single.toml", &pfm, &["--encode", "srgb"]);
    assert_fails(&o, "--encode srgb applies to a PNG", &pfm);
    let png = dir.path().join("a.png");
    let float = dir.path().join("b.pfm");
    let o = render(
        "scenes/single.toml",
        &png,
        &["--exposure", "1", "--float-out", float.to_str().unwrap()],
    );
    assert_fails(&o, "--exposure 1 applies to a PNG", &png);
    let o = render(
        "scenes/single.toml",
        &png,
        &["--encode", "srgb", "--algorithm", "recursive"],
    );
    assert_fails(&o, "not with --algorithm recursive", &png);
}
