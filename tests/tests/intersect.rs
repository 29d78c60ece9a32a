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
    assert!(
        textbook < 0.9,
        "textbook should lose the far sphere: {textbook}"
    );

    let near = case_scene("scaled_1e0");
    let mut render = |mode: Intersect| {
        b.render(&mode.apply(GpuScene::new(&near, near.max_bounces)))
            .unwrap()
    };
    let c = Comparison::new(&render(Intersect::Textbook), &render(Intersect::Robust)).unwrap();
    eprintln!("scaled_1e0 textbook vs robust: {c}");
    assert!(c.within_1 >= 0.99, "an ordinary scene: {c}");
});
