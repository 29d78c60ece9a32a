//! Every backend and layout against the CPU layered backend and the recursive f64
//! reference on code-built scenes (tolerance as host/tests/layered_vs_reference.rs: at
//! least 99.9% of pixels within 1/255; silhouette and shadow-edge pixels may flip in f32).

use strata::reference::recursive;
use strata::scene::gpu::GpuScene;
use strata::scene::Scene;
use strata_tests::scenes::field;
use strata_tests::{assert_close, backend_test, cpu_render};

fn check(backend: &mut strata::backend::AnyBackend, name: &str, scene: &Scene) {
    let image = backend
        .render(&GpuScene::new(scene, scene.max_bounces))
        .unwrap();
    let what = format!("{} on {name}", backend.describe());
    assert_close(
        &format!("{what} vs cpu"),
        &image,
        &cpu_render(scene),
        0.999,
        f64::MAX,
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

backend_test!(field_four_bounces, |backend| {
    check(backend, "field b4", &field(128, 96, 4, 24, 3));
});

backend_test!(field_no_bounce, |backend| {
    check(backend, "field b0", &field(96, 64, 0, 12, 2));
});

// More than 32 lights: two shadow-mask words per pixel.
backend_test!(field_forty_lights, |backend| {
    check(backend, "field 40 lights", &field(64, 48, 2, 10, 40));
});

// More spheres than one incremental batch of 48 KB holds (1024): several batches, and a
// hybrid prefix in shared memory with the rest from global memory.
backend_test!(field_many_spheres, |backend| {
    check(backend, "field 1100 spheres", &field(48, 32, 2, 1100, 2));
});

// A tile that is not a multiple of the block size, and rows shorter than a block.
backend_test!(odd_sizes, |backend| {
    check(backend, "field 37x23", &field(37, 23, 3, 8, 2));
    check(backend, "field 1x1", &field(1, 1, 3, 8, 2));
});
