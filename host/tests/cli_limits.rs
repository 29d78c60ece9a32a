//! Limits end to end: the CPU backend's memory plan (tiles within the memory the process
//! may use, a clean refusal of what cannot fit, never an allocation abort).

mod common;

use common::cli::{stderr, strata_env as strata};

use std::path::Path;
use std::process::{Command, Output};

use strata::backend::cpu::{plan_tile, tile_bytes_per_pixel, IMAGE_BYTES_PER_PIXEL};
use strata::scene::gpu::GpuScene;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// `strata ARGS` under `ulimit -v KB` (the address-space limit a user would set).
fn strata_under_ulimit(kb: u64, args: &[&str]) -> Output {
    let script = format!("ulimit -v {kb} && exec \"$0\" \"$@\"");
    Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_strata"))
        .args(args)
        .current_dir(ROOT)
        .output()
        .unwrap()
}

/// A scene of `width` x `height` and `bounces` bounces with two facing mirrors (so every
/// bounce is traced), written to `dir`.
fn mirror_scene(dir: &Path, width: u32, height: u32, bounces: u32) -> String {
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenes/mirrors.toml")).unwrap();
    let text = text
        .replace("width = 160", &format!("width = {width}"))
        .replace("height = 120", &format!("height = {height}"))
        .replace("max_bounces = 8", &format!("max_bounces = {bounces}"));
    let path = dir.join(format!("mirrors_{width}x{height}_{bounces}.toml"));
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// STRATA_CPU_MEMORY_LIMIT small enough for tiles of about a seventh of the image: the
/// image is bit for bit the one-tile render's.
#[test]
fn cpu_memory_limit_renders_in_tiles_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = mirror_scene(dir.path(), 160, 120, 8);
    let scene = strata::scene::load(Path::new(&scene_path)).unwrap();
    let gpu = GpuScene::new(&scene, scene.max_bounces);
    let pixels = 160 * 120;
    let limit = pixels * IMAGE_BYTES_PER_PIXEL
        + 2 * tile_bytes_per_pixel(&gpu, gpu.traced_layers()) * (pixels / 7);
    let forced = strata::backend::memory::Available {
        bytes: limit,
        source: "test",
    };
    let tile = plan_tile(&gpu, gpu.traced_layers(), Some(forced)).unwrap();
    assert!(tile < pixels / 6 && tile > 0, "tile of {tile} pixels");

    let (one, split) = (dir.path().join("one.pfm"), dir.path().join("split.pfm"));
    for (out, env) in [
        (&one, vec![]),
        (&split, vec![("STRATA_CPU_MEMORY_LIMIT", limit.to_string())]),
    ] {
        let env: Vec<(&str, &str)> = env.iter().map(|(k, v)| (*k, v.as_str())).collect();
        let png = out.with_extension("png");
        let o = strata(
            &[
                "render",
                &scene_path,
                "-o",
                png.to_str().unwrap(),
                "--float-out",
                out.to_str().unwrap(),
                "--backend",
                "cpu",
            ],
            &env,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert!(
        std::fs::read(&one).unwrap() == std::fs::read(&split).unwrap(),
        "the tiled render differs from the one-tile render"
    );
}

/// 16384x16384 with 1024 bounces (what the spec allows) under `ulimit -v` of 2 GB: the
/// image alone does not fit, so the render is refused before any work, naming the bytes.
#[test]
fn cpu_refuses_what_cannot_fit_under_ulimit() {
    let dir = tempfile::tempdir().unwrap();
    let scene = mirror_scene(dir.path(), 16384, 16384, 1024);
    let out = dir.path().join("big.png");
    let o = strata_under_ulimit(
        2_000_000,
        &[
            "render",
            &scene,
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains("strata: error:")
            && err.contains("16384x16384 render needs at least")
            && err.contains("bytes available ("),
        "stderr: {err}"
    );
    assert!(
        !err.contains("memory allocation") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!out.exists(), "{} was left behind", out.display());
}

/// 1024 bounces of a 256x256 image need about 1.1 GB of layers in one tile; under
/// `ulimit -v` of 600 MB they render in tiles (this aborted on an allocation).
#[test]
fn cpu_renders_in_tiles_under_ulimit() {
    let dir = tempfile::tempdir().unwrap();
    let scene = mirror_scene(dir.path(), 256, 256, 1024);
    let out = dir.path().join("deep.png");
    let o = strata_under_ulimit(
        600_000,
        &[
            "render",
            &scene,
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
        ],
    );
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    assert!(out.exists());
}

/// A sphere of radius 1e30 (it vanished on the f32 backends while `info` said the camera
/// was inside it) is refused by `info` and `render` alike, naming the key and the limit.
#[test]
fn radius_past_the_range_is_refused_by_info_and_render() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenes/inside.toml")).unwrap();
    let at = text.find("radius = ").expect("inside.toml has a radius");
    let end = at + text[at..].find('\n').unwrap();
    let text = format!("{}radius = 1e30{}", &text[..at], &text[end..]);
    let scene = dir.path().join("huge.toml");
    std::fs::write(&scene, text).unwrap();
    let scene = scene.to_str().unwrap();
    let out = dir.path().join("huge.png");
    for args in [
        vec!["info", scene],
        vec![
            "render",
            scene,
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
        ],
    ] {
        let o = strata(&args, &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("sphere[0].radius = 1e30: must be within 1e18 in absolute value"),
            "{args:?}: {err}"
        );
    }
    assert!(!out.exists());
}
