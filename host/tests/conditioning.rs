//! The conditioned criterion on a chaotic scene (SPD's sphereflake, size 4): the CPU's f32
//! image misses the plain 99.9% there and passes the conditioned one; an image of a
//! subtly wrong scene (a sphere moved, a light moved) fails it. And `strata check` says
//! which criterion passed.

mod common;

use common::cli::{p, strata};
use glam::DVec3;
use strata::backend::{AnyBackend, BackendKind, Layout};
use strata::conditioning::{self, judge, Rule, Sensitivity};
use strata::image_io::Image;
use strata::metrics::Comparison;
use strata::reference::recursive;
use strata::scene::{balls, gpu::GpuScene, Scene};

const SIDE: u32 = 128;

fn flake() -> Scene {
    let mut s = balls::generate(4, false);
    s.width = SIDE;
    s.height = SIDE;
    s
}

fn cpu_f32(scene: &Scene) -> Image {
    let mut b = AnyBackend::open(BackendKind::Cpu, Layout::Bvh).unwrap();
    b.render(&GpuScene::new(scene, scene.max_bounces)).unwrap()
}

/// The reference of `scene` and its sensitivity as `strata check` measures it.
fn yardstick(scene: &Scene) -> (Image, Sensitivity) {
    let reference = recursive::render(scene, scene.max_bounces);
    let s = Sensitivity::of(
        scene,
        scene.max_bounces,
        &reference,
        conditioning::CHECK_ULPS,
    )
    .unwrap();
    (reference, s)
}

#[test]
fn the_f32_sphereflake_misses_the_plain_criterion_and_passes_the_conditioned_one() {
    let scene = flake();
    let (reference, s) = yardstick(&scene);
    let image = cpu_f32(&scene);
    let plain = Comparison::new(&image, &reference).unwrap();
    assert!(plain.within_1 < 0.999, "no longer chaotic here: {plain}");
    let j = judge(&image, &reference, &s, &Rule::check(0.999)).unwrap();
    assert!(j.passes, "{j:?}");
    assert_eq!(j.within, plain.within_1);
}

#[test]
fn a_subtly_wrong_scene_fails_the_conditioned_criterion() {
    let scene = flake();
    let (reference, s) = yardstick(&scene);
    let rule = Rule::check(0.999);
    // The first child of the central sphere (radius 1/6) moved by 1% of its radius, about
    // a tenth of a pixel here.
    let mut sphere = scene.clone();
    let r = sphere.spheres[1].radius;
    sphere.spheres[1].center += DVec3::new(0.01 * r, 0.0, 0.0);
    // A light moved by 5% of its distance: the shadows and the shading shift. (At 1% the
    // conditioned criterion no longer sees it; docs/bvh.md.)
    let mut light = scene.clone();
    light.lights[0].position *= 1.05;
    // A light 2% dimmer.
    let mut dim = scene.clone();
    dim.lights[0].color *= 0.98;
    for (what, wrong) in [
        ("a sphere moved", sphere),
        ("a light moved", light),
        ("a light dimmed", dim),
    ] {
        for (how, image) in [
            ("f32", cpu_f32(&wrong)),
            ("f64", recursive::render(&wrong, wrong.max_bounces)),
        ] {
            let j = judge(&image, &reference, &s, &rule).unwrap();
            assert!(!j.passes, "{what} ({how}) passed: {j:?}");
            assert!(j.well_within < rule.min_within, "{what} ({how}): {j:?}");
        }
    }
}

#[test]
fn check_passes_the_chaotic_sphereflake_by_the_conditioned_criterion() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("balls4.toml");
    std::fs::write(&file, strata::scene::write::to_toml(&flake(), "test")).unwrap();
    let o = strata(&["check", p(&file), "--layout", "bvh"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let cpu = out
        .lines()
        .find(|l| l.contains("cpu bvh            vs reference"))
        .unwrap_or_else(|| panic!("no cpu bvh row: {out}"));
    assert!(
        cpu.contains("PASS") && cpu.contains("passed by conditioned"),
        "{cpu}"
    );
    assert!(
        out.contains("conditioning: the reference with the camera moved"),
        "{out}"
    );
    assert!(
        out.contains("passed by the conditioned criterion only"),
        "{out}"
    );
    // Only the bvh layout ran.
    assert!(!out.contains("cpu layered"), "{out}");
    // A tolerance no chaotic image meets still fails, with a non-zero exit.
    let o = strata(&["check", p(&file), "--layout", "bvh", "--min-within", "1"]);
    assert!(
        !o.status.success(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("failed: cpu bvh vs reference"));
}

#[test]
fn check_refuses_layout_auto() {
    let o = strata(&["check", "scenes/single.toml", "--layout", "auto"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--layout auto"));
}

#[test]
fn check_prints_the_conditioned_figures_when_asked() {
    let o = strata(&[
        "check",
        "scenes/single.toml",
        "--layout",
        "bvh",
        "--conditioning",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}");
    assert!(out.contains("passed by plain"), "{out}");
    assert!(
        !out.contains("passed by the conditioned criterion only"),
        "{out}"
    );
}
