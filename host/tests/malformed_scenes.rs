//! A corpus of malformed scene files through the real binary: each is a clear error that
//! names the file and the cause, a non-zero exit, no panic and no output file left.
//! (scene_validation.rs checks every rule's exact message through the library.)

use std::path::Path;
use std::process::Command;

const HEAD: &str = "[image]\nwidth = 8\nheight = 8\n\n[camera]\nposition = [0.0, 0.0, -5.0]\n\
look_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov_y_deg = 40.0\n\n[render]\nmax_bounces = 2\n";
const SPHERE: &str = "\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n\
color = [1.0, 0.5, 0.5]\nalpha = 0.3\n";

fn good() -> String {
    format!("{HEAD}{SPHERE}")
}

fn with(from: &str, to: &str) -> Vec<u8> {
    let g = good();
    assert!(g.contains(from), "{from:?}");
    g.replacen(from, to, 1).into_bytes()
}

/// Renders `bytes` as a scene file with the CPU backend; (success, stderr, output exists).
fn render(dir: &Path, name: &str, bytes: &[u8]) -> (bool, String, bool) {
    let scene = dir.join(format!("{name}.toml"));
    std::fs::write(&scene, bytes).unwrap();
    let out = dir.join(format!("{name}.png"));
    let o = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args([
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .args(["--backend", "cpu"])
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out.exists(),
    )
}

#[test]
fn malformed_scene_corpus() {
    let dir = tempfile::tempdir().unwrap();
    let junk: Vec<u8> = (0..=255u8).cycle().take(1024).collect();
    let corpus: Vec<(&str, Vec<u8>, &str)> = vec![
        ("not_toml", b"this is not a scene\n".to_vec(), "line 1"),
        ("empty", Vec::new(), "image: missing required key"),
        ("binary_junk", junk, "UTF-8"),
        ("nan_radius", with("radius = 1.0", "radius = nan"), "finite"),
        (
            "inf_center",
            with("center = [0.0", "center = [inf"),
            "finite",
        ),
        (
            "negative_radius",
            with("radius = 1.0", "radius = -1.0"),
            "must be > 0",
        ),
        ("huge_radius", with("radius = 1.0", "radius = 1e300"), "f32"),
        (
            "unknown_key",
            with("alpha = 0.3", "alpha = 0.3\nglow = 1"),
            "unknown key",
        ),
        (
            "bounces_1e9",
            with("max_bounces = 2", "max_bounces = 1000000000"),
            "max_bounces",
        ),
        (
            "bounces_past_i64",
            with("max_bounces = 2", "max_bounces = 99999999999999999999"),
            "render.max_bounces = 99999999999999999999: must be in 0..=1024 (line 12)",
        ),
        (
            "light_table",
            format!(
                "{}\n[light]\nposition = [1.0, 1.0, 1.0]\ncolor = [1.0, 1.0, 1.0]\n",
                good()
            )
            .into_bytes(),
            "must be an array of tables ([[light]]), not a table",
        ),
        (
            "up_zero",
            with("up = [0.0, 1.0, 0.0]", "up = [0, 0, 0]"),
            "camera.up = [0, 0, 0]: must not be zero",
        ),
        ("width_0", with("width = 8", "width = 0"), "image.width"),
        (
            "width_1e6",
            with("width = 8", "width = 1000000"),
            "image.width",
        ),
        (
            "up_parallel",
            with("up = [0.0, 1.0, 0.0]", "up = [0.0, 0.0, 3.0]"),
            "parallel",
        ),
        (
            "duplicate_key",
            with("height = 8", "height = 8\nheight = 9"),
            "duplicate key",
        ),
        (
            "negative_color",
            with("color = [1.0", "color = [-1.0"),
            "sphere[0].color",
        ),
        (
            "alpha_2",
            with("alpha = 0.3", "alpha = 2.0"),
            "sphere[0].alpha",
        ),
    ];
    for (name, bytes, cause) in &corpus {
        let (ok, err, exists) = render(dir.path(), name, bytes);
        assert!(!ok, "{name}: accepted");
        assert!(!err.contains("panicked"), "{name}: panicked: {err}");
        assert!(
            err.starts_with("strata: error: ") && err.contains(&format!("{name}.toml")),
            "{name}: the error should name the file: {err}"
        );
        assert!(err.contains(cause), "{name}: expected {cause:?} in: {err}");
        assert!(!exists, "{name}: left an output file");
    }
}

/// Valid edge cases of the same list: 0 bounces renders, and a UTF-8 byte-order mark is
/// accepted (the toml parser skips it) and renders as the file without it does.
#[test]
fn zero_bounces_and_byte_order_mark_render() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, err, exists) = render(
        dir.path(),
        "b0",
        &with("max_bounces = 2", "max_bounces = 0"),
    );
    assert!(ok && exists, "{err}");
    let (ok, err, _) = render(dir.path(), "plain", good().as_bytes());
    assert!(ok, "{err}");
    let mut bom = b"\xEF\xBB\xBF".to_vec();
    bom.extend_from_slice(good().as_bytes());
    let (ok, err, _) = render(dir.path(), "bom", &bom);
    assert!(ok, "{err}");
    let a = std::fs::read(dir.path().join("plain.png")).unwrap();
    let b = std::fs::read(dir.path().join("bom.png")).unwrap();
    assert_eq!(a, b, "the byte-order mark changed the image");
}
