//! `strata info` end to end: what it prints for a scene, and how it fails.

use std::process::Command;

fn info(path: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .arg("info")
        .arg(path)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap()
}

#[test]
fn describes_paper51() {
    let out = info("scenes/paper51.toml");
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for line in [
        "image               512 x 512",
        "spheres             51",
        "lights              3",
        "max bounces         3",
        "camera inside       no",
        "primary hits        100.00% (262144 of 262144 rays",
        "needs shadows       yes",
        "needs reflections   yes",
        "precision auto      f32: ",
        // render's default layout: the CPU takes the hierarchy for 51 spheres, and split
        // to walk it; CUDA and wgpu take fused over the flat sphere list.
        "plan layout         bvh on cpu, naive on cuda, naive on wgpu (auto)",
        "plan pipeline       split on cpu, fused on cuda, fused on wgpu (auto)",
    ] {
        assert!(text.contains(line), "missing {line:?} in\n{text}");
    }
}

#[test]
fn precision_rule_chooses_f64_for_the_walls() {
    let out = info("scenes/stress/walls_b16.toml");
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("precision auto      f64: "), "{text}");
}

#[test]
fn features_follow_the_scene() {
    let text = String::from_utf8(info("scenes/no_lights.toml").stdout).unwrap();
    assert!(text.contains("needs shadows       no"), "{text}");
    assert!(text.contains("light bounds        none"), "{text}");
    let text = String::from_utf8(info("scenes/single.toml").stdout).unwrap();
    assert!(text.contains("needs reflections   no"), "{text}");
    assert!(
        text.contains("reflective          0 of 1 sphere (alpha > 0)"),
        "{text}"
    );
    let text = String::from_utf8(info("scenes/inside.toml").stdout).unwrap();
    assert!(
        text.contains("camera inside       yes: sphere[0]"),
        "{text}"
    );
}

#[test]
fn bad_input_fails_with_a_message() {
    let out = info("scenes/does_not_exist.toml");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.starts_with("strata: error: scenes/does_not_exist.toml: No such file"),
        "{err}"
    );

    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let good = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/single.toml"
    ))
    .unwrap();
    std::fs::write(&bad, good.replace("radius = 1.0", "radius = -1")).unwrap();
    let out = info(bad.to_str().unwrap());
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(
        err.trim_end(),
        format!(
            "strata: error: {}: sphere[0].radius = -1: must be > 0",
            bad.display()
        )
    );
}

/// `strata info ... | head -1`: the reader goes away; strata must end quietly, not panic
/// on the broken pipe.
#[test]
fn closed_stdout_is_not_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["info", "scenes/paper51.toml"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // close the read end before strata prints
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "stderr: {err}");
}

/// Very large coordinates print in scientific notation, not as dozens of digits.
#[test]
fn large_numbers_are_readable() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("far.toml");
    let good = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/single.toml"
    ))
    .unwrap();
    let far = good.replace(
        "position = [4.0, 5.0, -6.0]",
        "position = [4.0e7, 5.0, -6.0]",
    );
    assert_ne!(far, good);
    std::fs::write(&path, far).unwrap();
    let out = info(path.to_str().unwrap());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("light bounds        [4.000e7, 5.000, -6.000] .. [4.000e7, 5.000, -6.000]"),
        "{text}"
    );
    assert!(
        text.contains("specular            no (0 spheres with"),
        "{text}"
    );
}

/// Every command that takes a scene says what SCENE is.
#[test]
fn scene_argument_has_help() {
    for command in ["render", "check", "info"] {
        let out = Command::new(env!("CARGO_BIN_EXE_strata"))
            .args([command, "--help"])
            .output()
            .unwrap();
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        let after = text
            .split_once("<SCENE>")
            .and_then(|(_, rest)| rest.split_once("<SCENE>"))
            .map(|(_, rest)| rest)
            .unwrap_or_else(|| panic!("{command}: no SCENE argument in\n{text}"));
        assert!(
            after.trim_start().starts_with("The scene file"),
            "{command}:\n{text}"
        );
    }
}

/// Every scene in scenes/ gets its plan, with what the scene leaves out.
#[test]
fn plan_of_every_scene() {
    for name in [
        "inside",
        "mirrors",
        "no_lights",
        "paper51",
        "single",
        "specular",
    ] {
        let text = String::from_utf8(info(&format!("scenes/{name}.toml")).stdout).unwrap();
        for key in [
            "plan shadows",
            "plan layers",
            "plan bound",
            "plan kernels",
            "plan layout",
        ] {
            assert!(text.contains(key), "{name}: no {key:?} in\n{text}");
        }
    }
    let text = String::from_utf8(info("scenes/no_lights.toml").stdout).unwrap();
    assert!(
        text.contains("plan shadows        no (no lights: no shadow stage)"),
        "{text}"
    );
    let text = String::from_utf8(info("scenes/single.toml").stdout).unwrap();
    assert!(
        text.contains("plan reflect        no (every alpha 0: one layer)"),
        "{text}"
    );
    assert!(text.contains("plan layers         1 of 2"), "{text}");
    assert!(text.contains("specular no, reflect no"), "{text}");
    assert!(
        text.contains("plan occluders      own sphere only for 1 of 1 light (light 0:"),
        "{text}"
    );
    // Two spheres side by side: the light below them is clear of the other sphere from
    // each, the two above are not.
    let text = String::from_utf8(info("scenes/specular.toml").stdout).unwrap();
    assert!(
        text.contains("plan occluders      own sphere only for 1 of 3 lights (light 2:"),
        "{text}"
    );
    let text = String::from_utf8(info("scenes/paper51.toml").stdout).unwrap();
    assert!(
        text.contains("plan occluders      all spheres (no light proved"),
        "{text}"
    );
}
