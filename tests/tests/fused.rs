//! The fused bounce computes what intersect, shadows, lighting and reflect compute, with
//! each pixel's shadow rays traced before its shading as the shadows stage traces them:
//! its image must be the split pipeline's bit for bit on every backend and flat layout,
//! with and without lights and highlights, and past 32 lights, where the lights after the
//! 32nd are traced while shading (tests/tests/wgpu.rs adds wgpu's small caches and tiles).
//! CUDA's fused bounce culls the spheres per warp (kernels-ptx/src/stages/packet.rs), so
//! on CUDA this also checks that the culling leaves out only spheres that change nothing.

use strata::backend::{Accumulate, AnyBackend, Compact, Pipeline};
use strata::scene::gpu::GpuScene;
use strata::scene::Scene;
use strata_tests::backend_test;
use strata_tests::scenes::field;

fn bits(b: &mut AnyBackend, scene: &Scene, pipeline: Pipeline) -> Vec<u32> {
    b.set_pipeline(pipeline).unwrap();
    strata_tests::image_bits(&b.render(&GpuScene::new(scene, scene.max_bounces)).unwrap())
}

backend_test!(fused_equals_split_bit_for_bit, |b| {
    b.set_accumulate(Accumulate::Stack);
    let busy = field(64, 48, 3, 30, 3);
    let mut dark = busy.clone();
    dark.lights.clear();
    let mut dull = busy.clone();
    dull.spheres.iter_mut().for_each(|s| s.specular = 0.0);
    let crowd = field(40, 30, 2, 12, 40);
    for (name, scene) in [
        ("busy", &busy),
        ("no lights", &dark),
        ("no highlights", &dull),
        ("40 lights", &crowd),
    ] {
        b.set_compact(Compact::Off);
        let split = bits(b, scene, Pipeline::Split);
        // Over every pixel and over work lists (CUDA's lists come in its packet order).
        for compact in [Compact::Off, Compact::On] {
            b.set_compact(compact);
            let fused = bits(b, scene, Pipeline::Fused);
            let differ = strata_tests::differing(&split, &fused);
            assert!(
                differ == 0,
                "{}: {name}, compaction {compact:?}: {differ} of {} channels of the fused image differ from the split one",
                b.describe(),
                split.len()
            );
        }
    }
});

/// Where the fused bounce culls per warp or subgroup (CUDA; wgpu's naive layout on an
/// adapter with subgroups, lavapipe's included): every scene of scenes/ and of the stress
/// suite (tiny, huge, far, grazing, nested), with each root formulation and the f64 test,
/// fused over every pixel and over work lists, is the split image bit for bit. `most`
/// caps the image size (lavapipe), the stress scenes being smaller still.
fn every_scene(b: &mut AnyBackend, most: Option<(u32, u32)>) {
    use strata::backend::{Intersect, Precision};
    b.set_accumulate(Accumulate::Stack);
    let mut files = strata_tests::scene_files();
    files.extend(strata_tests::toml_files(
        &strata_tests::scene_dir().join("stress"),
    ));
    let mut failed = Vec::new();
    for file in &files {
        let mut scene = strata::scene::load(file).unwrap_or_else(|e| panic!("{e}"));
        if let Some((w, h)) = most.filter(|&(w, h)| scene.width > w || scene.height > h) {
            (scene.width, scene.height) = (w, h);
        }
        for (intersect, precision) in [
            (Intersect::Robust, Precision::F32),
            (Intersect::Textbook, Precision::F32),
            (Intersect::Robust, Precision::F64),
        ] {
            let gpu = precision.apply(
                &scene,
                intersect.apply(GpuScene::new(&scene, scene.max_bounces)),
            );
            let mut image = |pipeline, compact| {
                b.set_compact(compact);
                b.set_pipeline(pipeline).unwrap();
                b.render(&gpu).map(|i| strata_tests::image_bits(&i))
            };
            let split = match image(Pipeline::Split, Compact::Off) {
                Ok(split) => split,
                Err(e) if precision == Precision::F64 => {
                    eprintln!("{}: f64 not run here: {e}", file.display());
                    continue;
                }
                Err(e) => panic!("{}: {e}", file.display()),
            };
            for compact in [Compact::Off, Compact::On] {
                let fused = image(Pipeline::Fused, compact).unwrap();
                let differ = strata_tests::differing(&split, &fused);
                if differ != 0 {
                    failed.push(format!(
                        "{} {intersect:?} {precision:?} compaction {compact:?}: {differ} channels differ",
                        file.display()
                    ));
                }
            }
        }
    }
    eprintln!(
        "{}: {} scenes, 3 sphere tests each",
        b.describe(),
        files.len()
    );
    assert!(
        failed.is_empty(),
        "fused differs from split:\n{}",
        failed.join("\n")
    );
}

#[test]
#[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
fn cuda_fused_equals_split_on_every_scene() {
    use strata::backend::{BackendKind, Layout};
    every_scene(
        &mut strata_tests::open(BackendKind::Cuda, Layout::Naive),
        None,
    );
}

#[test]
fn wgpu_fused_equals_split_on_every_scene() {
    use strata::backend::{BackendKind, Layout};
    every_scene(
        &mut strata_tests::open(BackendKind::Wgpu, Layout::Naive),
        Some((128, 96)),
    );
}
