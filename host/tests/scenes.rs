//! The committed scenes: every one loads, paper51.toml is exactly what its generator
//! prints and has the properties the benchmark needs, and the small scenes are what
//! scenes/README.md says they are.

use std::path::{Path, PathBuf};

use strata::scene::stats::{primary_hits, spheres_containing};
use strata::scene::{load, paper51, Scene};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

fn scene(name: &str) -> Scene {
    load(&scenes_dir().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_scene_loads() {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            load(&path).unwrap_or_else(|e| panic!("{e}"));
            names.push(path.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    names.sort();
    for expected in [
        "inside.toml",
        "mirrors.toml",
        "no_lights.toml",
        "paper51.toml",
        "single.toml",
        "specular.toml",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} missing: {names:?}"
        );
    }
}

#[test]
fn small_scenes_stay_small() {
    // The CPU reference renders these in tests; paper51 is the benchmark exception.
    for name in ["single", "mirrors", "inside", "no_lights", "specular"] {
        let s = scene(&format!("{name}.toml"));
        assert!(s.pixels() <= 160 * 120, "{name}: {} pixels", s.pixels());
    }
}

#[test]
fn paper51_is_what_the_generator_prints() {
    let committed = std::fs::read_to_string(scenes_dir().join("paper51.toml")).unwrap();
    assert!(
        committed == paper51::generate(),
        "scenes/paper51.toml is stale: run \
         `cargo run -p strata --example gen_paper51 > scenes/paper51.toml`"
    );
}

#[test]
fn paper51_matches_the_papers_configuration() {
    let s = scene("paper51.toml");
    assert_eq!((s.width, s.height), (512, 512));
    assert_eq!(s.spheres.len(), 51);
    assert_eq!(s.max_bounces, 3);
    assert!(s.lights.len() >= 2, "{} lights", s.lights.len());
    assert!(spheres_containing(&s, s.camera.position).is_empty());
    for (i, l) in s.lights.iter().enumerate() {
        assert!(
            spheres_containing(&s, l.position).is_empty(),
            "light[{i}] is inside a sphere: it would light nothing"
        );
    }
}

#[test]
fn paper51_is_dense() {
    let s = scene("paper51.toml");
    let hits = primary_hits(&s);
    assert_eq!(hits.rays(), 512 * 512);
    // Measured: every primary ray hits (1.0), 88.7% of them on the 50 layer spheres and
    // 11.3% on the backdrop (sphere[50]).
    assert!(
        hits.hit_fraction() >= 0.9,
        "hit fraction {}",
        hits.hit_fraction()
    );
    assert_eq!(hits.misses, 0);
    let backdrop = hits.per_sphere[50] as f64 / hits.rays() as f64;
    assert!(
        1.0 - backdrop >= 0.85,
        "the layers alone take only {:.3} of the rays",
        1.0 - backdrop
    );
    // Most spheres are seen directly, so the benchmark is not one big sphere.
    let seen = hits.per_sphere.iter().filter(|&&n| n > 0).count();
    assert!(seen >= 45, "only {seen} spheres are hit by primary rays");
}

#[test]
fn paper51_mixes_alphas_and_uses_specular() {
    let s = scene("paper51.toml");
    let matte = s.spheres.iter().filter(|s| s.alpha == 0.0).count();
    let mirrorish = s.spheres.iter().filter(|s| s.alpha >= 0.5).count();
    let between = s
        .spheres
        .iter()
        .filter(|s| s.alpha > 0.0 && s.alpha < 0.5)
        .count();
    assert!(
        matte >= 5 && mirrorish >= 5 && between >= 5,
        "{matte} {between} {mirrorish}"
    );
    let specular = s.spheres.iter().filter(|s| s.specular > 0.0).count();
    assert!(specular >= 10, "{specular} specular spheres");
}

#[test]
fn small_scenes_are_what_the_readme_says() {
    let inside = scene("inside.toml");
    assert_eq!(spheres_containing(&inside, inside.camera.position), vec![0]);
    assert!(scene("no_lights.toml").lights.is_empty());
    let mirrors = scene("mirrors.toml");
    assert_eq!(mirrors.max_bounces, 8);
    assert!(mirrors.spheres.iter().filter(|s| s.alpha >= 0.9).count() >= 2);
    let spec = scene("specular.toml");
    assert_ne!(spec.background, glam::DVec3::ZERO);
    assert!(spec.spheres.iter().all(|s| s.specular > 0.0));
    assert!(
        spec.lights.iter().any(|l| l.color.x != l.color.y),
        "coloured lights"
    );
    let single = scene("single.toml");
    assert_eq!((single.spheres.len(), single.lights.len()), (1, 1));
    assert!(
        ["single", "mirrors", "inside", "no_lights", "specular"]
            .iter()
            .any(|n| {
                let s = scene(&format!("{n}.toml"));
                s.width != s.height
            }),
        "at least one non-square scene"
    );
}

/// scenes/stress is what the generator writes (`strata stress --generate scenes/stress`),
/// so the committed files and host/src/stress/suite.rs cannot drift apart.
#[test]
fn stress_scenes_are_the_generators_output() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/stress");
    let cases = strata::stress::suite::cases();
    let mut names = std::collections::BTreeSet::new();
    for case in &cases {
        let path = dir.join(format!("{}.toml", case.name));
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (run strata stress --generate)", path.display()));
        assert_eq!(
            text,
            strata::stress::suite::file_text(case),
            "{}: differs from the generator: run `strata stress --generate scenes/stress`",
            path.display()
        );
        let file = strata::stress::run::load_file(&path).unwrap();
        assert_eq!(file.criteria, case.criteria, "{}", case.name);
        assert_eq!(file.limits, case.limits, "{}", case.name);
        names.insert(format!("{}.toml", case.name));
    }
    let on_disk: std::collections::BTreeSet<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    assert_eq!(
        on_disk, names,
        "scenes/stress holds files the generator does not make"
    );
}

/// scenes/glass/ (out of scenes/, which `strata check` and the GPU scripts run on every
/// backend, since the layered backends refuse transmission): each is what
/// scenes/README.md says.
#[test]
fn glass_scenes_are_what_the_readme_says() {
    use strata::reference::recursive::{closest_hit, primary_ray};
    use strata::reference::refract::split_at;
    use strata::scene::CameraBasis;

    let glass = |name: &str| scene(&format!("glass/{name}.toml"));
    let mut names: Vec<String> = std::fs::read_dir(scenes_dir().join("glass"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["bubble.toml", "diamond.toml", "field.toml", "glass.toml"]
    );
    for n in &names {
        let s = scene(&format!("glass/{n}"));
        assert!(s.glass().is_some(), "{n} has no glass");
        assert!(s.pixels() <= 320 * 240, "{n}: {} pixels", s.pixels());
    }

    let whitted = glass("glass");
    assert!(
        whitted.spheres.iter().any(|s| s.radius >= 1000.0),
        "no floor"
    );
    assert!(
        whitted
            .spheres
            .iter()
            .any(|s| s.alpha >= 0.8 && !s.is_glass()),
        "no mirror"
    );

    // The field mixes glass (of several indices) with mirrors.
    let field = glass("field");
    let iors: Vec<f64> = field
        .spheres
        .iter()
        .filter(|s| s.is_glass())
        .map(|s| s.ior)
        .collect();
    assert!(
        iors.len() >= 5 && iors.iter().any(|&i| i != iors[0]),
        "{iors:?}"
    );
    assert!(field.spheres.iter().filter(|s| s.alpha >= 0.8).count() >= 3);

    // The bubble (ior < 1) lies wholly inside the glass (ior > 1).
    let bubble = glass("bubble");
    let (outer, inner) = (&bubble.spheres[1], &bubble.spheres[2]);
    assert!(outer.is_glass() && outer.ior > 1.0 && inner.is_glass() && inner.ior < 1.0);
    assert!((inner.center - outer.center).length() + inner.radius < outer.radius);

    // Inside the diamond, most primary rays meet its wall past the critical angle.
    let diamond = glass("diamond");
    assert_eq!(diamond.spheres[0].ior, 2.42);
    assert_eq!(
        spheres_containing(&diamond, diamond.camera.position),
        vec![0]
    );
    let cam = CameraBasis::new(&diamond);
    let (mut wall, mut reflected) = (0, 0);
    for py in 0..diamond.height {
        for px in 0..diamond.width {
            let ray = primary_ray(&cam, px, py);
            let Some(hit) = closest_hit(&ray, &diamond.spheres).filter(|h| h.sphere == 0) else {
                continue;
            };
            wall += 1;
            reflected += split_at(&diamond.spheres[0], &ray, &hit)
                .refracted
                .is_none() as usize;
        }
    }
    assert!(
        wall > diamond.pixels() / 2,
        "{wall} primary rays reach the wall"
    );
    assert!(
        reflected * 2 > wall,
        "{reflected} of {wall} totally reflected"
    );
}
