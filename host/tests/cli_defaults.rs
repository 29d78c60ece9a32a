//! The defaults of issue 27, end to end: `--precision auto` (the default) takes f64 where
//! f32 is wrong and says so; the f64 reference holds at the edge of the range validation
//! accepts; `--layout auto` (the default) takes the hierarchy on a big scene; the default
//! pipeline on wgpu takes split where the fused bounce would pass the driver's loop
//! budget; the CPU accepts `--layout naive`; options that do not apply say what does.

use std::path::Path;
use std::process::Output;

mod common;
use common::cli::{ok, p, strata};
use strata::image_io::{self, Image};
use strata::metrics::Comparison;
use strata::scene::gpu::GpuScene;

/// The camera at the origin inside a sphere of radius `big` (alpha 0.5), a sphere of
/// radius 1e-3 at (0, 0, 5) (alpha 0.9), one light at (0, 0, `light_z`); 64x64, 4 bounces.
fn inside_big(big: &str, light_z: &str) -> String {
    format!(
        "[image]\nwidth = 64\nheight = 64\n\n\
         [camera]\nposition = [0.0, 0.0, 0.0]\nlook_at = [0.0, 0.0, 1.0]\nup = [0.0, 1.0, 0.0]\nfov_y_deg = 60.0\n\n\
         [render]\nmax_bounces = 4\n\n\
         [[light]]\nposition = [0.0, 0.0, {light_z}]\ncolor = [0.8, 0.8, 0.8]\n\n\
         [[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = {big}\ncolor = [0.6, 0.6, 0.7]\nalpha = 0.5\n\n\
         [[sphere]]\ncenter = [0.0, 0.0, 5.0]\nradius = 1e-3\ncolor = [0.9, 0.2, 0.2]\nalpha = 0.9\n"
    )
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    p(&path).to_string()
}

/// The largest channel any trace of `scene` can return (crate::plan::radiance_bound).
fn bound_of(scene: &str) -> f64 {
    let s = strata::scene::load(Path::new(scene)).unwrap();
    let g = GpuScene::new(&s, s.max_bounces);
    strata::plan::radiance_bound(&g.params, &g.spheres, &g.lights)
}

fn max_channel(image: &Image) -> f64 {
    image
        .pixels
        .iter()
        .flatten()
        .map(|&c| c as f64)
        .fold(0.0, f64::max)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// D3: f32 is wrong on this scene (values far past the radiance bound), and the default
/// render takes f64, says so on stderr with the rule's grounds, and matches the reference.
#[test]
fn precision_auto_is_the_default_and_takes_f64_where_f32_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "e9.toml", &inside_big("1e9", "-1.0"));
    let bound = bound_of(&scene);
    let info = String::from_utf8_lossy(&strata(&["info", &scene]).stdout).to_string();
    let line = info
        .lines()
        .find(|l| l.starts_with("precision auto"))
        .unwrap_or_else(|| panic!("{info}"));
    assert!(line.contains(" f64: "), "{line}");

    let out = |n: &str| p(&dir.path().join(n)).to_string();
    let (a_png, a_pfm) = (out("a.png"), out("a.pfm"));
    let err = ok(&strata(&[
        "render",
        &scene,
        "--backend",
        "cpu",
        "-o",
        &a_png,
        "--float-out",
        &a_pfm,
    ]));
    assert!(err.contains("strata: --precision auto: f64: "), "{err}");
    assert!(err.contains("sphere test f64 (--precision auto)"), "{err}");
    let (r_png, r_pfm) = (out("r.png"), out("r.pfm"));
    ok(&strata(&[
        "render",
        &scene,
        "--algorithm",
        "recursive",
        "-o",
        &r_png,
        "--float-out",
        &r_pfm,
    ]));
    let (f_png, f_pfm) = (out("f.png"), out("f.pfm"));
    let err = ok(&strata(&[
        "render",
        &scene,
        "--backend",
        "cpu",
        "--precision",
        "f32",
        "-o",
        &f_png,
        "--float-out",
        &f_pfm,
    ]));
    assert!(!err.contains("--precision auto"), "{err}");

    let read = |path: &str| image_io::read(Path::new(path)).unwrap();
    let (auto, reference, f32) = (read(&a_pfm), read(&r_pfm), read(&f_pfm));
    // What the rule guards against: f32 leaves the radiance bound on this scene.
    assert!(max_channel(&f32) > bound, "f32 max {}", max_channel(&f32));
    assert!(max_channel(&reference) <= bound);
    assert!(
        max_channel(&auto) <= bound,
        "auto max {}",
        max_channel(&auto)
    );
    let c = Comparison::new(&auto, &reference).unwrap();
    assert!(c.within_1 >= 0.999, "auto vs the reference: {c:?}");
    assert_eq!(c.non_finite, 0);
}

/// The scenes of the repository keep f32 under the default, and say nothing of it.
#[test]
fn precision_auto_keeps_f32_and_is_quiet_on_ordinary_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let err = ok(&strata(&[
        "render",
        "scenes/mirrors.toml",
        "--backend",
        "cpu",
        "-o",
        p(&out),
    ]));
    assert!(!err.contains("--precision auto: f64"), "{err}");
    assert!(err.contains("sphere test f32 (--precision auto)"), "{err}");
}

/// D4: at the edge of the accepted range (r = 1e18, light 1e17 away) the f64 reference
/// keeps every channel within the radiance bound.
#[test]
fn the_reference_holds_at_the_edge_of_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "edge2.toml", &inside_big("1e18", "-1e17"));
    let bound = bound_of(&scene);
    let (png, pfm) = (dir.path().join("r.png"), dir.path().join("r.pfm"));
    ok(&strata(&[
        "render",
        &scene,
        "--algorithm",
        "recursive",
        "--float-out",
        p(&pfm),
        "-o",
        p(&png),
    ]));
    let image = image_io::read(&pfm).unwrap();
    assert!(image.pixels.iter().flatten().all(|c| c.is_finite()));
    assert!(
        max_channel(&image) <= bound,
        "max {} > bound {bound}",
        max_channel(&image)
    );
}

/// D5: 70,000 random spheres render on the CPU with the hierarchy by default, and `info`
/// and `render --plan` say the same layout.
#[test]
fn layout_auto_is_the_default_and_takes_bvh_on_a_big_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("r.toml");
    ok(&strata(&[
        "scene",
        "random",
        "--spheres",
        "70000",
        "--seed",
        "1",
        "-o",
        p(&scene),
    ]));
    let out = dir.path().join("r.png");
    let err = ok(&strata(&[
        "render",
        p(&scene),
        "--backend",
        "cpu",
        "--plan",
        "-o",
        p(&out),
    ]));
    assert!(
        err.contains("strata: --layout auto: bvh (70000 spheres >= "),
        "{err}"
    );
    let layout = err
        .lines()
        .find(|l| l.starts_with("plan layout"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(layout.contains("bvh (auto: "), "{layout}");
    let info = String::from_utf8_lossy(&strata(&["info", p(&scene)]).stdout).to_string();
    assert!(info.contains("bvh on cpu"), "{info}");
}

/// D1: where one fused-bounce invocation would pass lavapipe's loop budget, the default
/// pipeline on wgpu takes split and says why (the scene: 31 lights over 2100 spheres,
/// on the naive layout, about 67,000 iterations an invocation; 16x16 pixels).
#[test]
fn pipeline_auto_takes_split_where_fused_would_pass_the_loop_budget() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from(
        "[image]\nwidth = 16\nheight = 16\n\n\
         [camera]\nposition = [0.0, 0.0, -60.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov_y_deg = 60.0\n\n\
         [render]\nmax_bounces = 1\n",
    );
    for k in 0..31 {
        text += &format!(
            "\n[[light]]\nposition = [{}.0, 40.0, -40.0]\ncolor = [0.02, 0.02, 0.02]\n",
            k - 15
        );
    }
    for i in 0..2100 {
        let (x, y) = ((i % 50) as f64 - 25.0, (i / 50) as f64 - 21.0);
        text += &format!(
            "\n[[sphere]]\ncenter = [{x}, {y}, 0.0]\nradius = 0.4\ncolor = [0.5, 0.5, 0.5]\nalpha = 0.0\n"
        );
    }
    let scene = write(dir.path(), "budget.toml", &text);
    let out = dir.path().join("w.png");
    let o = strata(&[
        "render",
        &scene,
        "--backend",
        "wgpu",
        "--layout",
        "naive",
        "-o",
        p(&out),
    ]);
    let err = ok(&o);
    if !err.contains("llvmpipe") {
        // The budget is llvmpipe's; a GPU adapter runs the fused bounce.
        assert!(err.contains("--pipeline auto: fused"), "{err}");
        return;
    }
    assert!(
        err.contains("--pipeline auto: split (fused would run "),
        "{err}"
    );
    assert!(out.exists());
    // Fused itself is refused there, as before, naming split.
    let o = strata(&[
        "render",
        &scene,
        "--backend",
        "wgpu",
        "--layout",
        "naive",
        "--pipeline",
        "fused",
        "-o",
        p(&dir.path().join("f.png")),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("use --pipeline split"),
        "{}",
        stderr(&o)
    );
}

/// D6: the CPU's sphere loop is the naive layout: docs/bvh.md's commands run as written.
#[test]
fn the_cpu_accepts_layout_naive() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    ok(&strata(&[
        "render",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--layout",
        "naive",
        "-o",
        p(&out),
    ]));
    let o = strata(&[
        "bench",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--layout",
        "naive",
        "--layout",
        "bvh",
        "--renders",
        "1",
        "--reference-renders",
        "1",
    ]);
    let table = String::from_utf8_lossy(&o.stdout).to_string();
    ok(&o);
    assert!(table.contains("cpu/split/"), "{table}");
    assert!(table.contains("cpu/bvh/split/"), "{table}");
}

#[track_caller]
fn refused(o: &Output, expected: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(&format!("strata: error: {expected}")), "{err}");
}

/// The messages of issue 27's list: each says what applies.
#[test]
fn options_that_do_not_apply_say_what_does() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let out = p(&out);
    let render = |extra: &[&str]| {
        let mut args = vec!["render", "scenes/single.toml", "-o", out];
        args.extend_from_slice(extra);
        strata(&args)
    };
    refused(
        &render(&["--layout", "bvh", "--algorithm", "recursive"]),
        "--layout bvh applies to --algorithm layered, not to --algorithm recursive",
    );
    refused(
        &render(&["--algorithm", "recursive", "--precision", "f32"]),
        "--precision f32 applies to --algorithm layered only; --algorithm recursive \
         computes in f64 throughout",
    );
    refused(
        &render(&["--algorithm", "naive", "--precision", "f64"]),
        "--precision f64 applies to --algorithm layered only; --algorithm naive computes \
         in f32 throughout",
    );
    let o = strata(&[
        "bench",
        "scenes/single.toml",
        "--algorithm",
        "recursive",
        "--precision",
        "f32",
    ]);
    refused(
        &o,
        "--precision f32 applies to --algorithm layered only; --algorithm recursive \
         computes in f64 throughout",
    );
    assert!(!Path::new(out).exists());
    // The CPU is device 0, as a wgpu adapter past the list is no device.
    let o = render(&["--backend", "cpu", "--devices", "7"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("there is no device 7"),
        "{}",
        stderr(&o)
    );
    for (option, value) in [("--bounces", "-1"), ("--tolerance", "-1")] {
        let o = render(&[option, value]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(!err.contains("unexpected argument"), "{err}");
        assert!(
            err.contains(&format!("'{value}'")) && err.contains(option),
            "{err}"
        );
    }
    let o = strata(&["bench", "scenes/single.toml", "--renders", "-1"]);
    assert!(
        !stderr(&o).contains("unexpected argument"),
        "{}",
        stderr(&o)
    );
    // Options that cannot go together are refused before the reference is rendered.
    let o = strata(&[
        "check",
        "scenes/single.toml",
        "--accumulate",
        "forward",
        "--compact",
        "on",
    ]);
    refused(&o, "--compact on applies to --accumulate stack only");
    assert!(!String::from_utf8_lossy(&o.stdout).contains("reference:"));
    // Help cites the spec where it is.
    for command in ["bench", "export", "render", "check"] {
        let help = String::from_utf8_lossy(&strata(&[command, "--help"]).stdout).to_string();
        assert!(!help.contains("SPEC.md"), "{command}: {help}");
    }
}
