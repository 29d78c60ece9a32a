//! `strata scene` end to end (the files it writes, its refusals), `--layout auto` saying
//! what it chose, and `strata check` of a sphereflake with the bvh rows.

mod common;

use common::cli::strata;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn writes_a_sphereflake_that_loads_with_spds_count() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("balls2.toml");
    let o = strata(&["scene", "balls", "--size", "2", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let scene = strata::scene::load(&out).unwrap();
    assert_eq!(scene.spheres.len(), 91);
    let head = std::fs::read_to_string(&out).unwrap();
    assert!(head.starts_with("# SPD \"balls\""), "{}", &head[..80]);
    assert!(head.contains("floor polygon is left out"));
}

#[test]
fn refuses_bad_sizes_and_unwritable_paths_without_leaving_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.toml");
    let o = strata(&["scene", "balls", "--size", "7", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("7 is not in 1..=6"),
        "{}",
        text(&o.stderr)
    );
    assert!(!out.exists());
    let o = strata(&[
        "scene",
        "random",
        "--spheres",
        "0",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(!out.exists());
    let missing = dir.path().join("no/such/dir/x.toml");
    let o = strata(&[
        "scene",
        "random",
        "--spheres",
        "10",
        "-o",
        missing.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("strata: error:") && err.contains("no/such/dir"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn layout_auto_says_what_it_chose() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    for (scene, chosen) in [
        ("scenes/single.toml", "naive"),
        ("scenes/paper51.toml", "bvh"),
    ] {
        let o = strata(&[
            "render",
            scene,
            "-o",
            png.to_str().unwrap(),
            "--backend",
            "cpu",
            "--layout",
            "auto",
            "--bounces",
            "0",
        ]);
        let err = text(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert!(
            err.contains(&format!("--layout auto: {chosen} (")),
            "{scene}: {err}"
        );
    }
}

#[test]
fn check_passes_a_sphereflake_with_the_bvh_rows() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("balls3.toml");
    let mut scene = strata::scene::balls::generate(3, false);
    scene.width = 64;
    scene.height = 64;
    let text_ = strata::scene::write::to_toml(&scene, "test");
    std::fs::write(&file, text_).unwrap();
    let o = strata(&["check", file.to_str().unwrap()]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("cpu bvh            vs reference  PASS"),
        "{out}"
    );
    assert!(
        out.contains("cpu bvh            vs cpu layered PASS  max abs 0.000e0"),
        "{out}"
    );
}
