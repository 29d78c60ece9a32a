//! The plan's savings on every backend: the kernels specialised for a scene give the
//! general kernels' image bit for bit, and the bounce cut-off stays within the bound it
//! states, of the full render and of the f64 reference.

use strata::backend::{Accumulate, AnyBackend, Pipeline};
use strata::occluders::Occluders;
use strata::plan::{Plan, DEFAULT_TOLERANCE};
use strata::reference::recursive;
use strata::scene::{gpu::GpuScene, Scene};
use strata_tests::{backend_test, image_bits, scene_named};

/// mirrors.toml with no highlight anywhere: lights and reflections, but no specular term.
fn matte_mirrors() -> Scene {
    let mut s = scene_named("mirrors.toml");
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
            image_bits(&special) == image_bits(&general),
            "{}: {pipeline:?}: the specialised kernels changed the image",
            backend.describe()
        );
    }
    backend.set_pipeline(Pipeline::Split).unwrap();
});

backend_test!(cut_stays_within_its_bound, |backend| {
    // 100 bounces between two mirrors of alpha 0.9: the cut leaves out the deepest layers.
    let s = scene_named("mirrors.toml");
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
    let s = scene_named("paper51.toml");
    let exact = GpuScene::new(&s, s.max_bounces);
    let default = exact.clone().with_tolerance(DEFAULT_TOLERANCE);
    assert_eq!(Plan::of(&default).cut.layers, exact.layers());
    let a = backend.render(&exact).unwrap();
    let b = backend.render(&default).unwrap();
    assert!(image_bits(&a) == image_bits(&b), "{}", backend.describe());
});

backend_test!(a_scene_needing_more_kernels_gets_them, |backend| {
    // The same shape (size, layers, counts) but a highlight: the session of the matte
    // scene, whose kernels leave the highlight out, must not serve it.
    let s = scene_named("mirrors.toml");
    let shiny = GpuScene::new(&s, s.max_bounces);
    let matte = matte_mirrors();
    let matte = GpuScene::new(&matte, matte.max_bounces);
    let first = backend.render(&shiny).unwrap();
    // Another shape in between, so that the matte scene opens a session of its own.
    backend.render(&GpuScene::new(&s, 1)).unwrap();
    backend.render(&matte).unwrap();
    let again = backend.render(&shiny).unwrap();
    assert!(
        image_bits(&first) == image_bits(&again),
        "{}",
        backend.describe()
    );
});

/// A ring of reflective, shiny spheres far apart with lights at its centre and above it,
/// each proved blocked only by the hit's own sphere, and one light on the ring's axis
/// through two spheres, which is not.
fn spread() -> Scene {
    use glam::DVec3;
    use strata::scene::{Camera, Light, Sphere};
    let spheres = (0..6)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 6.0;
            Sphere {
                center: DVec3::new(5.0 * a.cos(), 0.0, 5.0 * a.sin()),
                radius: 1.0 + 0.1 * k as f64,
                color: DVec3::new(0.3 + 0.1 * k as f64, 0.6, 0.9 - 0.1 * k as f64),
                alpha: 0.5,
                specular: 0.8,
                shininess: 24.0,
                transmission: 0.0,
                ior: 1.5,
            }
        })
        .collect();
    let light = |x, y, z| Light {
        position: DVec3::new(x, y, z),
        color: DVec3::splat(0.4),
    };
    Scene {
        width: 48,
        height: 36,
        camera: Camera {
            position: DVec3::new(0.0, 9.0, -9.0),
            look_at: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 60.0,
        },
        max_bounces: 3,
        background: DVec3::new(0.2, 0.3, 0.5),
        ambient: DVec3::splat(0.1),
        lights: vec![
            light(0.0, 0.0, 0.0),
            light(0.0, 7.0, 0.0),
            light(12.0, 0.0, 0.0),
        ],
        spheres,
    }
}

/// Every light the plan proved gets the full scan's image with its own sphere tested alone.
fn own_sphere_case(backend: &mut AnyBackend) {
    for (s, proved) in [
        (spread(), vec![true, true, false]),
        (scene_named("specular.toml"), vec![false, false, true]),
    ] {
        let robust = GpuScene::new(&s, s.max_bounces);
        let plan = Plan::of(&robust);
        assert_eq!(plan.occluders, Occluders::Proved(proved), "{plan}");
        // The textbook roots round worst; the margin covers them too.
        let mut textbook = robust.clone();
        textbook.params.intersect = strata_kernels::INTERSECT_TEXTBOOK;
        for (gpu, pipeline) in [robust, textbook]
            .iter()
            .flat_map(|g| Pipeline::ALL.map(|p| (g, p)))
        {
            // The megakernel composites forward only.
            let accumulate = match pipeline {
                Pipeline::Mega => Accumulate::Forward,
                _ => Accumulate::Stack,
            };
            backend.set_accumulate(accumulate);
            backend.set_pipeline(pipeline).unwrap();
            let own = backend.render(&with_specialise(gpu.clone(), true)).unwrap();
            let all = backend
                .render(&with_specialise(gpu.clone(), false))
                .unwrap();
            assert!(
                image_bits(&own) == image_bits(&all),
                "{}: {pipeline:?}: testing the own sphere only changed the image",
                backend.describe()
            );
        }
        backend.set_pipeline(Pipeline::Split).unwrap();
        backend.set_accumulate(Accumulate::Stack);
    }
}

backend_test!(own_sphere_shadows_equal_the_full_scan, |backend| {
    own_sphere_case(backend)
});

/// The flag forced on the light the ring's spheres shadow for one another changes the
/// image, so the identity above compares kernels that did skip the other spheres.
fn flag_case(backend: &mut AnyBackend) {
    let s = spread();
    let gpu = with_specialise(GpuScene::new(&s, s.max_bounces), false);
    let mut forced = gpu.clone();
    forced.lights[2].occluders = strata_kernels::OCCLUDERS_OWN;
    for pipeline in Pipeline::ALL {
        backend.set_pipeline(pipeline).unwrap();
        backend.set_accumulate(match pipeline {
            Pipeline::Mega => Accumulate::Forward,
            _ => Accumulate::Stack,
        });
        let honest = backend.render(&gpu).unwrap();
        let skipped = backend.render(&forced).unwrap();
        assert!(
            image_bits(&honest) != image_bits(&skipped),
            "{}: {pipeline:?}: the forced flag changed nothing",
            backend.describe()
        );
    }
    backend.set_pipeline(Pipeline::Split).unwrap();
    backend.set_accumulate(Accumulate::Stack);
}

backend_test!(the_occluder_flag_is_honoured, |backend| {
    flag_case(backend)
});

/// The bvh layout's shadow walk, whose own sphere comes from the original list.
mod bvh_layout {
    use super::*;
    use strata::backend::{BackendKind, Layout};

    fn both(kind: BackendKind) {
        let mut backend = strata_tests::open(kind, Layout::Bvh);
        own_sphere_case(&mut backend);
        flag_case(&mut backend);
    }
    #[test]
    fn cpu() {
        both(BackendKind::Cpu)
    }
    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn cuda() {
        both(BackendKind::Cuda)
    }
    #[test]
    fn wgpu() {
        both(BackendKind::Wgpu)
    }
}
