//! Every backend against the recursive f64 reference on every scene in scenes/ (paper51
//! among them): the check `strata check` makes, as a test.
//!
//! Tolerance: >= 99.9% of pixels within 1/255 of the f64 reference (the CUDA issue's
//! figure), every pixel finite. Not a bound on the max: an f32 ray that grazes a
//! silhouette or a shadow boundary may take the other side and differ by a whole colour
//! (host/tests/layered_vs_reference.rs explains the figures). Measured on the CPU layered
//! backend: paper51 99.998% within 1/255 (5 pixels out, max 0.096); the small scenes 100%.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use strata::image_io::Image;
use strata::metrics::Comparison;
use strata::reference::recursive;
use strata::scene::{self, gpu::GpuScene};
use strata_tests::{backend_test, scene_files};

/// The reference of each scene, rendered once per test binary (the backends' arms share it).
fn reference(path: &Path) -> Image {
    static CACHE: OnceLock<Mutex<HashMap<PathBuf, Image>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(img) = cache.lock().unwrap().get(path) {
        return img.clone();
    }
    let s = scene::load(path).unwrap();
    let img = recursive::render(&s, s.max_bounces);
    cache.lock().unwrap().insert(path.to_owned(), img.clone());
    img
}

backend_test!(every_scene_matches_reference, |backend| {
    let mut failures = Vec::new();
    for path in scene_files() {
        let s = scene::load(&path).unwrap();
        let image = backend.render(&GpuScene::new(&s, s.max_bounces)).unwrap();
        let cmp = Comparison::new(&image, &reference(&path)).unwrap();
        eprintln!("{}: {}: {cmp}", backend.describe(), path.display());
        if !(cmp.max_abs.is_finite() && cmp.within_1 >= 0.999) {
            failures.push(format!("{}: {cmp}", path.display()));
        }
    }
    assert!(
        failures.is_empty(),
        "outside tolerance:\n{}",
        failures.join("\n")
    );
});
