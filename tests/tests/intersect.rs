//! `--intersect textbook` against `robust` on every backend: on the stress suite's small
//! sphere 4.1e3 away the textbook quadratic loses the sphere (b^2 - 4ac cancels in f32)
//! while the robust roots keep it; on an ordinary scene the two agree.

use strata::backend::Intersect;
use strata::metrics::Comparison;
use strata::reference::recursive;
use strata::scene::{self, gpu::GpuScene};
use strata::stress::{criteria, suite};
use strata_tests::backend_test;

fn case_scene(name: &str) -> scene::Scene {
    let case = suite::cases()
        .into_iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no stress case {name}"));
    scene::parse(&suite::file_text(&case), name).unwrap()
}

backend_test!(textbook_against_robust, |b| {
    let far = case_scene("far_small_4.1e3");
    let reference = recursive::render(&far, far.max_bounces);
    let mut within = |mode: Intersect| {
        let g = mode.apply(GpuScene::new(&far, far.max_bounces));
        let image = b.render(&g).unwrap();
        criteria::within_1(&image, &reference)
    };
    let (robust, textbook) = (within(Intersect::Robust), within(Intersect::Textbook));
    eprintln!("far_small_4.1e3 within 1/255: robust {robust}, textbook {textbook}");
    assert!(robust >= 0.99, "robust: {robust}");
    if b.layout().is_paper() {
        assert!(
            textbook < 0.9,
            "textbook should lose the far sphere: {textbook}"
        );
    } else {
        // The bvh layout's leaves test with the robust roots whatever --intersect says
        // (stages/bvh.rs takes the precision alone).
        assert_eq!(textbook, robust, "the bvh layout's textbook rows");
    }

    let near = case_scene("scaled_1e0");
    let mut render = |mode: Intersect| {
        b.render(&mode.apply(GpuScene::new(&near, near.max_bounces)))
            .unwrap()
    };
    let c = Comparison::new(&render(Intersect::Textbook), &render(Intersect::Robust)).unwrap();
    eprintln!("scaled_1e0 textbook vs robust: {c}");
    assert!(c.within_1 >= 0.99, "an ordinary scene: {c}");
});

/// The two formulations as functions: the same roots for an ordinary ray, and for a
/// unit sphere 4.1e3 away the textbook discriminant cancels to nothing where the robust
/// one still sees the sphere.
#[test]
fn textbook_roots_cancel_far_away() {
    use strata_kernels::intersect::{sphere_t, sphere_t_by, sphere_t_textbook, SphereTest};
    use strata_kernels::math::Vec3;
    use strata_kernels::{Sphere, INTERSECT_ROBUST, INTERSECT_TEXTBOOK};
    let sphere = |z: f32| Sphere {
        center: [0.0, 0.0, z],
        radius: 1.0,
        ..Sphere::default()
    };
    let o = Vec3::from_array([0.0; 3]);
    let d = Vec3::from_array([0.0, 0.0, 1.0]);
    let near = sphere(5.0);
    assert_eq!(sphere_t(o, d, &near), 4.0);
    assert_eq!(sphere_t_textbook(o, d, &near), 4.0);
    // A ray 0.5 off the axis of a sphere 4.1e3 away: hit at t = 4100 - sqrt(0.75).
    let far = sphere(4100.0);
    let off = Vec3::from_array([0.5, 0.0, 0.0]);
    let robust = sphere_t_by(SphereTest::f32(INTERSECT_ROBUST), off, d, &far);
    let textbook = sphere_t_by(SphereTest::f32(INTERSECT_TEXTBOOK), off, d, &far);
    let exact = 4100.0 - 0.75f64.sqrt();
    assert!((robust as f64 - exact).abs() < 1e-2, "robust {robust}");
    assert!(
        (textbook as f64 - exact).abs() > 1e-2,
        "textbook {textbook} should have lost the root"
    );
}
