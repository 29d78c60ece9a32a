//! The fused bounce computes what intersect, shadows, lighting and reflect compute, with
//! each pixel's shadow rays traced before its shading as the shadows stage traces them:
//! its image must be the split pipeline's bit for bit on every backend and flat layout,
//! with and without lights and highlights, and past 32 lights, where the lights after the
//! 32nd are traced while shading (tests/tests/wgpu.rs adds wgpu's small caches and tiles).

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
    b.set_compact(Compact::Off);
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
        let split = bits(b, scene, Pipeline::Split);
        let fused = bits(b, scene, Pipeline::Fused);
        let differ = split.iter().zip(&fused).filter(|(a, b)| a != b).count();
        assert!(
            differ == 0,
            "{}: {name}: {differ} of {} channels of the fused image differ from the split one",
            b.describe(),
            split.len()
        );
    }
});
