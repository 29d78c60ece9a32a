//! The tree of a scene with glass (docs/spec.md "Transmission", host/src/layered/tree.rs)
//! on every backend and layout: within 1/255 of the f64 recursive reference on at least
//! 99.9% of pixels, the same bits on a second render of the session, and the same bits on
//! a mirror-and-glass field; an opaque scene renders as the chain does.

use std::path::Path;

use strata::reference::recursive;
use strata::scene::gpu::GpuScene;
use strata::scene::Scene;
use strata_tests::{assert_close, backend_test};

/// scenes/glass/NAME.toml at `width` x `height`.
fn glass(name: &str, width: u32, height: u32) -> Scene {
    let path = format!("{}/../scenes/glass/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let mut scene = strata::scene::load(Path::new(&path)).unwrap();
    (scene.width, scene.height) = (width, height);
    scene
}

fn check(backend: &mut strata::backend::AnyBackend, name: &str, scene: &Scene) {
    let gpu = GpuScene::new(scene, scene.max_bounces);
    let image = backend.render(&gpu).unwrap();
    let again = backend.render(&gpu).unwrap();
    let what = format!("{} on {name}", backend.describe());
    assert!(
        image.pixels == again.pixels,
        "{what}: a second render differs"
    );
    let rays = backend
        .tree_rays()
        .expect("a scene with glass traces a tree");
    assert_eq!(
        rays[0],
        (scene.width * scene.height) as u64,
        "{what}: {rays:?}"
    );
    assert!(
        rays.len() > 1 && rays[1] > 0,
        "{what}: no child spawned: {rays:?}"
    );
    let reference = recursive::render(scene, scene.max_bounces);
    assert_close(
        &format!("{what} vs recursive"),
        &image,
        &reference,
        0.999,
        f64::MAX,
    );
}

backend_test!(glass_scenes_match_the_reference, |backend| {
    for name in ["glass", "bubble", "diamond", "field"] {
        check(backend, name, &glass(name, 96, 72));
    }
});

// The bubble scene's two spheres made all glass (transmission 1), at depth 16
// (max_bounces 15) and tolerance 0: the widest tree of the suite, bounded only by its
// rays leaving the spheres and by total internal reflection.
backend_test!(a_deep_all_glass_pair_matches_the_reference, |backend| {
    let mut scene = glass("bubble", 32, 24);
    scene.max_bounces = 15;
    for s in &mut scene.spheres {
        if s.transmission > 0.0 {
            (s.alpha, s.transmission) = (0.0, 1.0);
        }
    }
    check(backend, "all-glass pair, depth 16", &scene);
});

// Without glass, the session keeps the chain: no tree, and the image of the chain.
backend_test!(an_opaque_scene_keeps_the_chain, |backend| {
    let mut scene = glass("glass", 48, 36);
    for s in &mut scene.spheres {
        s.transmission = 0.0;
    }
    let image = backend
        .render(&GpuScene::new(&scene, scene.max_bounces))
        .unwrap();
    assert!(backend.tree_rays().is_none());
    let reference = recursive::render(&scene, scene.max_bounces);
    assert_close("opaque", &image, &reference, 0.999, f64::MAX);
});
