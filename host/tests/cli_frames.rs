//! `strata render --frames A..B` end to end on the CPU backend: each frame is, bit for bit,
//! the still render of a scene whose `[camera]` is that frame's interpolated camera; one
//! frame per job (the documented shell loop) gives the same files as one run; bad paths,
//! ranges and names are refused with a message naming the cause and no file written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::cli::{ok, p, root, strata};

/// Exit 1, a `strata: error:` naming `cause`, no panic, nothing in `dir` but the scene.
fn assert_fails(o: &Output, cause: &str, dir: &Path) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains("strata: error:") && err.contains(cause),
        "expected {cause:?} in: {err}"
    );
    assert!(!err.contains("panicked"), "panicked: {err}");
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| !n.ends_with(".toml"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// scenes/mirrors.toml with its `[camera]` replaced by `camera`.
fn mirrors_with_camera(camera: &str) -> String {
    let text = std::fs::read_to_string(root().join("scenes/mirrors.toml")).unwrap();
    let start = text.find("[camera]").unwrap();
    let end = text.find("[render]").unwrap();
    format!("{}{camera}\n{}", &text[..start], &text[end..])
}

/// The camera path of docs/jobs.md: frames 0..4, the position moving by exact binary
/// steps and the field of view by 2 degrees a frame, so the interpolated cameras are
/// exact decimals.
const KEYS: &str = "
[[camera.key]]
frame = 0
position = [0.0, 1.5, -7.0]
look_at = [0.0, 0.0, 0.0]

[[camera.key]]
frame = 4
position = [4.0, 1.5, -3.0]
look_at = [0.0, 0.0, 0.0]
fov_y_deg = 53.0
";

/// The interpolated camera of frame `f` of KEYS, as a `[camera]` table (up defaults to
/// [camera]'s, fov from 45 to 53).
fn camera_of_frame(f: u32) -> String {
    let x = f as f64;
    format!(
        "[camera]\nposition = [{x:?}, 1.5, {:?}]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov_y_deg = {:?}\n",
        -7.0 + x,
        45.0 + 2.0 * x
    )
}

fn animated_scene(dir: &Path) -> PathBuf {
    let scene = dir.join("scene.toml");
    let text = std::fs::read_to_string(root().join("scenes/mirrors.toml")).unwrap();
    std::fs::write(&scene, text + KEYS).unwrap();
    scene
}

#[test]
fn each_frame_is_the_still_render_of_its_interpolated_camera() {
    let dir = tempfile::tempdir().unwrap();
    let scene = animated_scene(dir.path());
    let frames = dir.path().join("f_%04d.pfm");
    let pngs = dir.path().join("g%d.png");
    ok(&strata(&[
        "render",
        p(&scene),
        "--backend",
        "cpu",
        "--frames",
        "0..4",
        "-o",
        p(&frames),
    ]));
    // The 8-bit path too (a PNG-only render reads back quantised images).
    ok(&strata(&[
        "render",
        p(&scene),
        "--backend",
        "cpu",
        "--frames",
        "1..3",
        "-o",
        p(&pngs),
    ]));
    let mut seen = Vec::new();
    for f in 0..=4u32 {
        let still = dir.path().join(format!("still{f}.toml"));
        std::fs::write(&still, mirrors_with_camera(&camera_of_frame(f))).unwrap();
        let pfm = dir.path().join(format!("still{f}.pfm"));
        let png = dir.path().join(format!("still{f}.png"));
        let args = ["render", p(&still), "--backend", "cpu", "-o"];
        ok(&strata(&[&args[..], &[p(&pfm)]].concat()));
        let frame = std::fs::read(dir.path().join(format!("f_{f:04}.pfm"))).unwrap();
        assert!(
            frame == std::fs::read(&pfm).unwrap(),
            "frame {f} differs from the still render of its camera"
        );
        seen.push(frame);
        if (1..=3).contains(&f) {
            ok(&strata(&[&args[..], &[p(&png)]].concat()));
            let frame = std::fs::read(dir.path().join(format!("g{f}.png"))).unwrap();
            assert!(
                frame == std::fs::read(&png).unwrap(),
                "PNG frame {f} differs"
            );
        }
    }
    // The camera moves: no two frames alike (else the test could not tell frames apart).
    for i in 0..seen.len() {
        for j in i + 1..seen.len() {
            assert!(seen[i] != seen[j], "frames {i} and {j} are the same image");
        }
    }
}

#[test]
fn the_documented_frame_loop_gives_the_one_run_frames() {
    let dir = tempfile::tempdir().unwrap();
    animated_scene(dir.path());
    let doc = std::fs::read_to_string(root().join("docs/jobs.md")).unwrap();
    let line = doc
        .lines()
        .find(|l| l.starts_with("for f in "))
        .expect("docs/jobs.md has the frame loop");
    let bin = Path::new(env!("CARGO_BIN_EXE_strata")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!("set -e\n{line}\n"))
        .env("PATH", path)
        .current_dir(dir.path())
        .output()
        .unwrap();
    ok(&o);
    let one_run = dir.path().join("one_%04d.png");
    let scene = dir.path().join("scene.toml");
    let args = ["render", p(&scene), "--backend", "cpu", "--frames", "0..4"];
    ok(&strata(&[&args[..], &["-o", p(&one_run)]].concat()));
    for f in 0..=4 {
        let job = std::fs::read(dir.path().join(format!("frame_{f:04}.png"))).unwrap();
        let one = std::fs::read(dir.path().join(format!("one_{f:04}.png"))).unwrap();
        assert!(
            job == one,
            "frame {f} of its own job differs from the one run's"
        );
    }
}

#[test]
fn bad_camera_paths_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("scenes/mirrors.toml")).unwrap();
    let key = |frame: i64, extra: &str| {
        format!(
            "\n[[camera.key]]\nframe = {frame}\nposition = [0.0, 1.5, -7.0]\nlook_at = [0.0, 0.0, 0.0]\n{extra}"
        )
    };
    let out = dir.path().join("f%d.png");
    for (keys, cause) in [
        (
            key(3, "") + &key(3, ""),
            "camera.key[1].frame = 3: must be greater than camera.key[0].frame (3)",
        ),
        (key(-1, ""), "camera.key[0].frame = -1: must be in 0..="),
        (
            key(0, "up = [0.0, -1.5, 7.0]\n"),
            "camera.key[0].up = [0, -1.5, 7]: must not be parallel",
        ),
        (
            key(0, "fov_y_deg = 180.0\n"),
            "camera.key[0].fov_y_deg = 180",
        ),
        (key(0, "zoom = 2.0\n"), "zoom: unknown key"),
        (
            key(0, "") + &key(2, "up = [0.0, -1.0, 0.0]\n"),
            "camera.key (frame 1, between camera.key[0] and camera.key[1]).up",
        ),
    ] {
        let scene = dir.path().join("bad.toml");
        std::fs::write(&scene, text.clone() + &keys).unwrap();
        let o = strata(&[
            "render",
            p(&scene),
            "--backend",
            "cpu",
            "--frames",
            "0..2",
            "-o",
            p(&out),
        ]);
        assert_fails(&o, cause, dir.path());
    }
}

#[test]
fn bad_ranges_and_names_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = animated_scene(dir.path());
    let plain = root().join("scenes/mirrors.toml");
    let out = dir.path().join("f%d.png");
    let render = |scene: &Path, frames: &str, out: &Path, extra: &[&str]| {
        let args = ["render", p(scene), "--backend", "cpu", "--frames", frames];
        strata(&[&args[..], &["-o", p(out)], extra].concat())
    };
    // Frame 5 is past the path: refused before frame 0 is written.
    let o = render(&scene, "0..5", &out, &[]);
    assert_fails(
        &o,
        "frame 5 is outside the camera path, which covers frames 0..4",
        dir.path(),
    );
    let o = render(&plain, "0..1", &out, &[]);
    assert_fails(&o, "the scene has no [[camera.key]]", dir.path());
    for bad in ["4..2", "x", "1..y"] {
        // clap's usage error: exit 2.
        let o = render(&scene, bad, &out, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--frames {bad}: {err}");
        assert!(
            err.contains("--frames") && !err.contains("panicked"),
            "{err}"
        );
    }
    let o = render(&scene, "4..2", &out, &[]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("the first frame is after the last"));
    let o = render(&scene, "0..1", &dir.path().join("f.png"), &[]);
    assert_fails(
        &o,
        "name one file per frame with one %d or %0Nd",
        dir.path(),
    );
    let o = render(&scene, "0..1", &dir.path().join("f%d.jpg"), &[]);
    assert_fails(&o, "jpg", dir.path());
    let o = render(
        &scene,
        "0..1",
        &out,
        &["--float-out", p(&dir.path().join("f.pfm"))],
    );
    assert_fails(&o, "--float-out", dir.path());
    let o = render(
        &scene,
        "0..1",
        &dir.path().join("t.pfm"),
        &["--tile", "0/2"],
    );
    assert_fails(&o, "give one frame, --frames K..K (not 0..1)", dir.path());
    let o = render(&scene, "0..1", &out, &["--algorithm", "naive"]);
    assert_fails(
        &o,
        "--frames renders with --algorithm layered only",
        dir.path(),
    );
}

#[test]
fn info_names_the_camera_path() {
    let dir = tempfile::tempdir().unwrap();
    let scene = animated_scene(dir.path());
    let o = strata(&["info", p(&scene)]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("camera path         2 keys, frames 0..4 (strata render --frames)"),
        "{text}"
    );
    let o = strata(&["info", "scenes/mirrors.toml"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("camera path         none"), "{text}");
}

#[test]
fn tiles_of_a_frame_assemble_to_that_frame() {
    let dir = tempfile::tempdir().unwrap();
    let scene = animated_scene(dir.path());
    let frames = dir.path().join("f%d.pfm");
    let args = ["render", p(&scene), "--backend", "cpu"];
    ok(&strata(
        &[&args[..], &["--frames", "1..2", "-o", p(&frames)]].concat(),
    ));
    let tile = |frame: u32, i: u32| {
        // The frame number in the tile's name through the pattern.
        let out = dir.path().join(format!("f%d_t{i}.pfm"));
        let k = format!("{frame}..{frame}");
        let t = format!("{i}/3");
        ok(&strata(
            &[&args[..], &["--frames", &k, "--tile", &t, "-o", p(&out)]].concat(),
        ));
        dir.path().join(format!("f{frame}_t{i}.pfm"))
    };
    let tiles: Vec<PathBuf> = (0..3).map(|i| tile(2, i)).collect();
    let out = dir.path().join("out.pfm");
    let assemble = |tiles: &[PathBuf]| {
        let mut a = vec!["assemble"];
        a.extend(tiles.iter().map(|t| p(t)));
        a.extend_from_slice(&["-o", p(&out)]);
        strata(&a)
    };
    ok(&assemble(&tiles));
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(dir.path().join("f2.pfm")).unwrap(),
        "frame 2's tiles assembled differ from frame 2"
    );
    std::fs::remove_file(&out).unwrap();
    // A tile of another frame is refused, naming both.
    let other = tile(1, 2);
    let o = assemble(&[tiles[0].clone(), tiles[1].clone(), other]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("is of frame 1, but") && err.contains("has frame 2"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn frames_on_several_devices_are_the_one_device_frames() {
    let dir = tempfile::tempdir().unwrap();
    let scene = animated_scene(dir.path());
    let args = ["render", p(&scene), "--backend", "cpu", "--frames", "0..3"];
    let one = dir.path().join("one%d.pfm");
    ok(&strata(&[&args[..], &["-o", p(&one)]].concat()));
    let on = dir.path().join("on%d.pfm");
    let devices = ["--devices", "0,1", "--band-rows", "7", "-o", p(&on)];
    let log =
        String::from_utf8_lossy(&strata(&[&args[..], &devices[..]].concat()).stderr).to_string();
    assert!(log.contains("on cpu[0], cpu[1]: bands of 7 rows"), "{log}");
    for f in 0..=3 {
        let a = std::fs::read(dir.path().join(format!("one{f}.pfm"))).unwrap();
        let b = std::fs::read(dir.path().join(format!("on{f}.pfm"))).unwrap();
        assert!(a == b, "frame {f} on two devices differs from one device");
    }
    // A tile is one device's job.
    let tiles = dir.path().join("tiles");
    std::fs::create_dir(&tiles).unwrap();
    let t = tiles.join("t.pfm");
    let o = strata(&[
        "render",
        p(&scene),
        "--backend",
        "cpu",
        "--frames",
        "1",
        "--tile",
        "0/2",
        "--devices",
        "0,1",
        "-o",
        p(&t),
    ]);
    assert_fails(
        &o,
        "--devices renders whole images: it does not combine with --tile",
        &tiles,
    );
}

/// `--tolerance` cuts the bounces of each frame as of a still render.
#[test]
fn frames_render_the_planned_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = animated_scene(dir.path());
    let still = dir.path().join("still.toml");
    std::fs::write(&still, mirrors_with_camera(&camera_of_frame(2))).unwrap();
    let frame = dir.path().join("f%d.pfm");
    let one = dir.path().join("one.pfm");
    let exact = dir.path().join("exact.pfm");
    let args = ["--backend", "cpu", "--tolerance"];
    ok(&strata(
        &[
            &["render", p(&scene), "--frames", "2", "-o", p(&frame)][..],
            &args,
            &["1"],
        ]
        .concat(),
    ));
    ok(&strata(
        &[&["render", p(&still), "-o", p(&one)][..], &args, &["1"]].concat(),
    ));
    ok(&strata(
        &[&["render", p(&still), "-o", p(&exact)][..], &args, &["0"]].concat(),
    ));
    let read = |p: &Path| std::fs::read(p).unwrap();
    assert!(read(&one) != read(&exact), "--tolerance 1 cut nothing here");
    assert!(
        read(&dir.path().join("f2.pfm")) == read(&one),
        "--frames ignored --tolerance"
    );
}
