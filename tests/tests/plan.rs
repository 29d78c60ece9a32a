//! The plan's savings on every backend: the kernels specialised for a scene give the
//! general kernels' image bit for bit, and the bounce cut-off stays within the bound it
//! states, of the full render and of the f64 reference.

use strata::backend::Pipeline;
use strata::image_io::Image;
use strata::plan::{Plan, DEFAULT_TOLERANCE};
use strata::reference::recursive;
use strata::scene::{self, gpu::GpuScene, Scene};
use strata_tests::{backend_test, scene_files};

/// A scene of scenes/ (found as `scene_files` finds them: STRATA_SCENES on the GPU machine).
fn load(name: &str) -> Scene {
    let path = scene_files()
        .into_iter()
        .find(|p| p.file_name().is_some_and(|f| f == name))
        .unwrap_or_else(|| panic!("{name} not in scenes/"));
    scene::load(&path).unwrap()
}

fn bits(image: &Image) -> Vec<u32> {
    image.pixels.iter().flatten().map(|c| c.to_bits()).collect()
}

/// mirrors.toml with no highlight anywhere: lights and reflections, but no specular term.
fn matte_mirrors() -> Scene {
    let mut s = load("mirrors.toml");
    for sphere in &mut s.spheres {
        sphere.specular = 0.0;
    }
    s
}

fn with_specialise(mut gpu: GpuScene, on: bool) -> GpuScene {
    gpu.specialise = on;
    gpu
}

backend_test!(specialised_kernels_equal_the_general_ones, |backend| {
    let s = matte_mirrors();
    let gpu = GpuScene::new(&s, s.max_bounces);
    let plan = Plan::of(&gpu);
    assert!(plan.features.shadows && !plan.features.specular && plan.features.reflect);
    for pipeline in [Pipeline::Split, Pipeline::Fused] {
        backend.set_pipeline(pipeline).unwrap();
        let special = backend.render(&with_specialise(gpu.clone(), true)).unwrap();
        let general = backend
            .render(&with_specialise(gpu.clone(), false))
            .unwrap();
        assert!(
            bits(&special) == bits(&general),
            "{}: {pipeline:?}: the specialised kernels changed the image",
            backend.describe()
        );
    }
    backend.set_pipeline(Pipeline::Split).unwrap();
});

backend_test!(cut_stays_within_its_bound, |backend| {
    // 100 bounces between two mirrors of alpha 0.9: the cut leaves out the deepest layers.
    let s = load("mirrors.toml");
    let bounces = 100;
    let cut_scene = GpuScene::new(&s, bounces).with_tolerance(DEFAULT_TOLERANCE);
    let plan = Plan::of(&cut_scene);
    assert!(plan.cut.layers < plan.cut.max_layers, "{plan}");
    assert!(
        plan.cut.bound > 0.0 && plan.cut.bound < DEFAULT_TOLERANCE,
        "{plan}"
    );
    let cut = backend.render(&cut_scene).unwrap();
    let full = backend.render(&GpuScene::new(&s, bounces)).unwrap();
    let reference = recursive::render(&s, bounces);
    // f32 rounding of the two unwinds, on values of order 1.
    let rounding = 1e-5;
    let mut worst = 0.0f64;
    for ((c, f), r) in cut.pixels.iter().zip(&full.pixels).zip(&reference.pixels) {
        for k in 0..3 {
            let (c, f, r) = (c[k] as f64, f[k] as f64, r[k] as f64);
            worst = worst.max((c - f).abs());
            assert!(
                (c - f).abs() <= plan.cut.bound + rounding,
                "cut {c} full {f}"
            );
            assert!(
                (c - r).abs() <= (f - r).abs() + plan.cut.bound + rounding,
                "cut {c} full {f} reference {r}"
            );
        }
    }
    eprintln!(
        "{}: cut to {} of {} layers, bound {:.3e}, largest change {worst:.3e}",
        backend.describe(),
        plan.cut.layers,
        plan.cut.max_layers,
        plan.cut.bound
    );
});

backend_test!(nothing_cut_is_bit_identical, |backend| {
    let s = load("paper51.toml");
    let exact = GpuScene::new(&s, s.max_bounces);
    let default = exact.clone().with_tolerance(DEFAULT_TOLERANCE);
    assert_eq!(Plan::of(&default).cut.layers, exact.layers());
    let a = backend.render(&exact).unwrap();
    let b = backend.render(&default).unwrap();
    assert!(bits(&a) == bits(&b), "{}", backend.describe());
});

backend_test!(a_scene_needing_more_kernels_gets_them, |backend| {
    // The same shape (size, layers, counts) but a highlight: the session of the matte
    // scene, whose kernels leave the highlight out, must not serve it.
    let s = load("mirrors.toml");
    let shiny = GpuScene::new(&s, s.max_bounces);
    let matte = matte_mirrors();
    let matte = GpuScene::new(&matte, matte.max_bounces);
    let first = backend.render(&shiny).unwrap();
    // Another shape in between, so that the matte scene opens a session of its own.
    backend.render(&GpuScene::new(&s, 1)).unwrap();
    backend.render(&matte).unwrap();
    let again = backend.render(&shiny).unwrap();
    assert!(bits(&first) == bits(&again), "{}", backend.describe());
});
