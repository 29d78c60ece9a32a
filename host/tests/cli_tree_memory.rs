//! The tree's memory stays what the plan allots (host/src/layered/tree.rs): under a
//! memory limit that holds a few rows of the deep all-glass pair's queues, the image is
//! rendered in smaller bands and is the same bits as without the limit; a limit under
//! what one pixel's tree needs is a clear error, no abort and no file. One binary: the
//! limit is an environment variable of the child.

mod common;

use common::cli::{stderr, strata_env};

#[test]
fn a_tree_past_the_memory_limit_renders_in_bands_or_fails_clearly() {
    let dir = tempfile::tempdir().unwrap();
    // The bubble scene's two spheres made all glass, 15 bounces: a tree of 16 depths.
    let text = include_str!("../../scenes/glass/bubble.toml")
        .replace("width = 240", "width = 48")
        .replace("height = 240", "height = 36")
        .replace("max_bounces = 8", "max_bounces = 15")
        .replace("transmission = 0.95", "transmission = 1.0");
    let scene = dir.path().join("deep.toml");
    std::fs::write(&scene, text).unwrap();
    let scene = scene.to_str().unwrap();
    let render = |out: &str, limit: Option<&str>| {
        let env: Vec<_> = limit
            .map(|l| ("STRATA_CPU_MEMORY_LIMIT", l))
            .into_iter()
            .collect();
        let args = [
            "render",
            scene,
            "--backend",
            "cpu",
            "--tolerance",
            "0",
            "-o",
            out,
        ];
        let o = strata_env(&args, &env);
        (o.status.code(), stderr(&o))
    };
    let free = dir.path().join("free.pfm");
    let (code, err) = render(free.to_str().unwrap(), None);
    assert_eq!(code, Some(0), "{err}");
    // About 2 MB: a frame of a few thousand queue entries (some 700 bytes each), where
    // the deepest depth of the whole image needs tens of thousands.
    let banded = dir.path().join("banded.pfm");
    let (code, err) = render(banded.to_str().unwrap(), Some("2000000"));
    assert_eq!(code, Some(0), "{err}");
    assert!(
        std::fs::read(&free).unwrap() == std::fs::read(&banded).unwrap(),
        "the banded tree differs from the whole one"
    );
    // Room for a few hundred entries: one pixel's deepest depth does not fit.
    let none = dir.path().join("none.pfm");
    let (code, err) = render(none.to_str().unwrap(), Some("400000"));
    assert_eq!(code, Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("the tree of one pixel has") && err.contains("the frame holds"),
        "{err}"
    );
    assert!(!none.exists());
}
