//! The bvh layout on wgpu (lavapipe in CI): the same image as the naive layout, bit for
//! bit (both call math.wgsl's sphere_t), and SPD's sphereflake at sizes 1 to 3 against
//! the f64 reference; sizes 4 and 5, chaotic in f32, by the conditioned criterion.

use strata::backend::{AnyBackend, BackendKind, Layout};
use strata::conditioning::{judge, Rule, Sensitivity, CHECK_ULPS};
use strata::metrics::Comparison;
use strata::reference::recursive;
use strata::scene::gpu::GpuScene;
use strata::scene::{balls, random, Scene};
use strata_tests::{open, scenes::field};

fn small(mut s: Scene, side: u32) -> Scene {
    s.width = side;
    s.height = side;
    s
}

fn render(b: &mut AnyBackend, g: &GpuScene) -> strata::image_io::Image {
    b.render(g).unwrap()
}

#[test]
fn bvh_equals_naive_on_wgpu() {
    let mut naive = open(BackendKind::Wgpu, Layout::Naive);
    let mut tree = open(BackendKind::Wgpu, Layout::Bvh);
    for (name, scene) in [
        ("field b3", field(64, 48, 3, 40, 3)),
        ("balls 3", small(balls::generate(3, false), 48)),
        ("balls 2 + floor", small(balls::generate(2, true), 48)),
        ("random 2000", small(random::generate(2000, 3), 48)),
    ] {
        let g = GpuScene::new(&scene, scene.max_bounces);
        let (a, b) = (render(&mut naive, &g), render(&mut tree, &g));
        let c = Comparison::new(&b, &a).unwrap();
        assert!(c.max_abs == 0.0, "{name}: bvh vs naive: {c}");
    }
}

#[test]
fn sphereflake_sizes_1_to_3_match_the_reference_on_wgpu() {
    let mut tree = open(BackendKind::Wgpu, Layout::Bvh);
    for size in 1..=3 {
        let scene = small(balls::generate(size, false), 64);
        let g = GpuScene::new(&scene, scene.max_bounces);
        let image = render(&mut tree, &g);
        let reference = recursive::render(&scene, scene.max_bounces);
        let c = Comparison::new(&image, &reference).unwrap();
        assert!(c.within_1 >= 0.999, "balls {size}: {c}");
    }
}

#[test]
fn sphereflake_sizes_4_and_5_pass_the_conditioned_criterion_on_wgpu() {
    let mut tree = open(BackendKind::Wgpu, Layout::Bvh);
    for size in 4..=5 {
        let scene = small(balls::generate(size, false), 128);
        let b = scene.max_bounces;
        let image = render(&mut tree, &GpuScene::new(&scene, b));
        let reference = recursive::render(&scene, b);
        let s = Sensitivity::of(&scene, b, &reference, CHECK_ULPS).unwrap();
        let j = judge(&image, &reference, &s, &Rule::check(0.999)).unwrap();
        assert!(j.passes, "balls {size}: {j:?}");
    }
}
