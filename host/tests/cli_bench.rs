//! `strata bench` and `strata report` end to end on a tiny scene: the rows of the JSON,
//! the report's files, the sweeps, and how both fail on bad input.

mod common;

use common::cli::{stderr, strata};

use std::path::{Path, PathBuf};

use serde_json::Value;

/// scenes/paper51.toml at 16x16 (two bounces), in `dir`.
fn tiny_scene(dir: &Path) -> PathBuf {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/paper51.toml");
    let text = std::fs::read_to_string(root)
        .unwrap()
        .replace("width = 512", "width = 16")
        .replace("height = 512", "height = 16")
        .replace("max_bounces = 3", "max_bounces = 2");
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn rows(path: &Path) -> Vec<Value> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v.as_array().unwrap().clone()
}

fn row<'a>(rows: &'a [Value], config: &str) -> &'a Value {
    rows.iter()
        .find(|r| r["config"] == config)
        .unwrap_or_else(|| panic!("no row {config} in {rows:?}"))
}

#[test]
fn bench_writes_the_paper_table_as_json_and_the_report_draws_it() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let json = dir.path().join("out.json");
    let o = strata(&[
        "bench",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--algorithm",
        "naive",
        "--algorithm",
        "layered",
        // The sphere loop, whose counts are known (auto takes bvh for 51 spheres).
        "--layout",
        "naive",
        "--renders",
        "3",
        "--warmup",
        "1",
        "--reference-renders",
        "2",
        "--count",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("recursive/f64/b2"), "{stdout}");
    let rows = rows(&json);
    assert_eq!(rows.len(), 3, "{rows:?}");
    let reference = row(&rows, "recursive/f64/b2");
    assert_eq!(reference["renders"], 2);
    assert_eq!(reference["speedup"]["wall"], 1.0);
    assert_eq!(reference["wall_ms"]["n"], 2);
    assert!(reference["device_ms"].is_null());
    assert!(reference["note"].as_str().unwrap().contains("2 renders"));
    let cpu = row(&rows, "cpu/split/f32/b2");
    assert_eq!(cpu["peer"], false);
    assert_eq!(cpu["wall_ms"]["n"], 3);
    assert_eq!(cpu["config_detail"]["pipeline"], "split");
    assert_eq!(cpu["config_detail"]["precision"], "f32");
    assert!(
        cpu["error"]["within_1_255"].as_f64().unwrap() >= 0.99,
        "{cpu}"
    );
    assert!(cpu["error"]["rmse"].as_f64().unwrap() < 1e-3);
    assert!(cpu["error"]["flip_mean"].as_f64().is_some());
    assert!(cpu["speedup"]["wall"].as_f64().unwrap() > 0.0);
    assert!(cpu["machine"]["cores"].as_u64().unwrap() >= 1);
    // 256 primary rays, each testing all 51 spheres, and more for the bounces.
    assert!(cpu["counts"]["sphere_tests"].as_u64().unwrap() >= 256 * 51);
    // Algorithm 2 is wrong where a reflective sphere is hit more than once.
    let naive = row(&rows, "naive-alg2/f32/b2");
    assert!(naive["error"]["rmse"].as_f64().unwrap() > cpu["error"]["rmse"].as_f64().unwrap());

    let out = dir.path().join("report");
    let o = strata(&[
        "report",
        json.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("benchmarks.md")).unwrap();
    assert!(
        md.contains("| cpu/split/f32/b2 |") && md.contains("## Method"),
        "{md}"
    );
    assert!(md.contains("plots/tiny-error-time.svg"), "{md}");
    let svg = std::fs::read_to_string(out.join("plots/tiny-error-time.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Pareto front"));
    let png = std::fs::read(out.join("plots/tiny-error-time.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

/// `--backend wgpu --pipeline fused` rows in every layout asked (wgpu's fused bounce finds
/// the closest hit as the layout's intersect does), each checked against the reference.
#[test]
fn bench_has_wgpu_fused_rows_in_every_layout() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let json = dir.path().join("out.json");
    let mut args = vec![
        "bench",
        scene.to_str().unwrap(),
        "--backend",
        "wgpu",
        "--pipeline",
        "split",
        "--pipeline",
        "fused",
    ];
    for layout in ["naive", "incremental", "hybrid", "bvh"] {
        args.extend(["--layout", layout]);
    }
    args.extend([
        "--renders",
        "1",
        "--warmup",
        "0",
        "--reference-renders",
        "1",
    ]);
    args.extend(["--json", json.to_str().unwrap()]);
    let o = strata(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = rows(&json);
    for layout in ["naive", "incremental", "hybrid", "bvh"] {
        let fused = row(&rows, &format!("wgpu/{layout}/fused/f32/b2"));
        assert_eq!(fused["config_detail"]["pipeline"], "fused");
        assert!(
            fused["error"]["within_1_255"].as_f64().unwrap() >= 0.999,
            "{fused}"
        );
        row(&rows, &format!("wgpu/{layout}/split/f32/b2"));
    }
}

#[test]
fn the_bounce_sweep_measures_against_the_converged_image() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let json = dir.path().join("sweep.json");
    let o = strata(&[
        "bench",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--renders",
        "1",
        "--warmup",
        "0",
        "--reference-renders",
        "1",
        "--sweep",
        "bounces",
        "--sweep-values",
        "0,1,8",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = rows(&json);
    assert_eq!(rows.len(), 6, "{rows:?}");
    let rmse = |c: &str| row(&rows, c)["error"]["rmse"].as_f64().unwrap();
    for r in &rows {
        assert_eq!(r["sweep"]["kind"], "bounces");
        assert!(r["error_against"].as_str().unwrap().contains("256 bounces"));
    }
    // More bounces come closer to the converged image.
    // (The layout is auto's for the scene's 51 spheres on the CPU.)
    assert!(rmse("cpu/bvh/split/f32/b0") > rmse("cpu/bvh/split/f32/b8"));
    assert!(rmse("recursive/f64/b1") > rmse("recursive/f64/b8"));
}

#[test]
fn the_sphere_sweep_and_a_skipped_reference() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let json = dir.path().join("spheres.json");
    let o = strata(&[
        "bench",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--renders",
        "1",
        "--reference-renders",
        "1",
        "--sweep",
        "spheres",
        "--sweep-values",
        "8,64",
        // 16 x 16 x 8 spheres x 3 layers runs; with 64 spheres it does not.
        "--reference-max-work",
        "10000",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("recursive reference skipped"),
        "{}",
        stderr(&o)
    );
    let rows = rows(&json);
    let at = |n: u64| -> Vec<&Value> { rows.iter().filter(|r| r["sweep"]["value"] == n).collect() };
    assert_eq!(at(8).len(), 2);
    assert_eq!(at(64).len(), 1, "no reference row at 64 spheres");
    assert!(at(64)[0]["error"].is_null());
    assert_eq!(at(64)[0]["scene_info"]["spheres"], 64);
}

#[test]
fn bad_input_fails_with_a_message_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let json = dir.path().join("missing-dir/out.json");
    let o = strata(&[
        "bench",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--renders",
        "1",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("out.json") && !stderr(&o).contains("panicked"));
    assert!(!json.exists());

    let o = strata(&["bench", scene.to_str().unwrap(), "--renders", "0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--renders"), "{}", stderr(&o));

    // A backend named on the command line must open (a GPU check must not pass by skipping).
    let o = strata(&[
        "bench",
        scene.to_str().unwrap(),
        "--backend",
        "cuda",
        "--renders",
        "1",
    ]);
    if o.status.success() {
        eprintln!("CUDA opened here: the named-backend failure was not exercised");
    } else {
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains("must open"), "{}", stderr(&o));
    }

    let not_json = dir.path().join("x.json");
    std::fs::write(&not_json, "not json").unwrap();
    let out = dir.path().join("rep");
    let o = strata(&[
        "report",
        not_json.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("x.json") && stderr(&o).contains("not a strata bench JSON"));
    assert!(!out.join("benchmarks.md").exists());
}

/// A peer that is strata itself (`strata render --float-out`), at `bounces`: right at the
/// scene's bounces, wrong at others.
fn fake_peer(dir: &Path, scene: &Path, bounces: u32) -> String {
    let script = dir.join(format!("peer{bounces}.sh"));
    std::fs::write(
        &script,
        format!(
            "set -e\n\"{}\" render \"{}\" -o \"$2.png\" --float-out \"$2\" --backend cpu --bounces {bounces}\n\
             printf '{{\"device\": \"test\", \"device_ms\": [1.5, 2.5], \"wall_ms\": []}}' > \"$3\"\n",
            env!("CARGO_BIN_EXE_strata"),
            scene.display()
        ),
    )
    .unwrap();
    format!("sh {}", script.display())
}

#[test]
fn peers_are_checked_against_the_reference_before_they_are_timed() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let json = dir.path().join("peers.json");
    let good = format!("good={}", fake_peer(dir.path(), &scene, 2));
    let bad = format!("bad={}", fake_peer(dir.path(), &scene, 0));
    let o = strata(&[
        "bench",
        scene.to_str().unwrap(),
        "--algorithm",
        "recursive",
        "--renders",
        "2",
        "--reference-renders",
        "1",
        "--peer",
        &good,
        "--peer",
        &bad,
        "--peer",
        "broken=false",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = rows(&json);
    let good = row(&rows, "good/b2");
    assert_eq!(good["peer"], true);
    assert_eq!(good["device_ms"]["median"], 2.0);
    assert!(good["wall_ms"].is_null());
    assert_eq!(good["machine"]["card"], "test");
    assert!(good["error"]["within_1_255"].as_f64().unwrap() >= 0.99);
    assert!(good["speedup"]["device"].as_f64().unwrap() > 0.0);
    let bad = row(&rows, "bad/b2");
    assert!(
        bad["device_ms"].is_null(),
        "a peer that fails the check is not timed"
    );
    assert!(bad["note"].as_str().unwrap().contains("failed the check"));
    let broken = row(&rows, "broken/b2");
    assert!(
        broken["note"].as_str().unwrap().contains("failed"),
        "{broken}"
    );
}
