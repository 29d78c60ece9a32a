//! Shared helpers of the cross-backend tests: [`backend_test!`] runs one test body on
//! every backend, so a new backend gets every test at once.

pub use strata;

use strata::backend::{AnyBackend, BackendKind, Layout};

/// Opens a backend for a test that asked for it. A test that asked for a backend and
/// cannot have it fails with the reason: GPU tests are `#[ignore]`d where no GPU is
/// expected (so they count as skipped, not passed) and run with `--include-ignored` by
/// ci/gpu-check.sh.
pub fn open(kind: BackendKind, layout: Layout) -> AnyBackend {
    match AnyBackend::open(kind, layout) {
        Ok(b) => {
            eprintln!("backend: {}", b.describe());
            b
        }
        Err(e) => panic!("{kind:?} backend requested by this test but not available: {e}"),
    }
}

/// `backend_test!(name, |backend| { ... });` defines `name::cpu`, `name::cpu_bvh`,
/// `name::cuda_naive`, `name::cuda_incremental`, `name::cuda_hybrid`, `name::cuda_bvh`
/// (ignored without a GPU), and `name::wgpu_naive`, `name::wgpu_incremental`,
/// `name::wgpu_hybrid`, `name::wgpu_bvh`: every layout of [`Layout::ALL`] on each backend
/// (the CPU's one sphere loop serves the paper's three), each running the body with that
/// backend as `&mut AnyBackend`. The wgpu arms are not ignored: CI runs them
/// on Mesa's lavapipe, and without any adapter they fail, naming the package to install.
#[macro_export]
macro_rules! backend_test {
    ($name:ident, |$b:ident| $body:block) => {
        mod $name {
            #[allow(unused_imports)]
            use super::*;
            use $crate::strata::backend::{AnyBackend, BackendKind, Layout};

            fn body($b: &mut AnyBackend) $body

            #[test]
            fn cpu() {
                body(&mut $crate::open(BackendKind::Cpu, Layout::Naive));
            }
            #[test]
            #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
            fn cuda_naive() {
                body(&mut $crate::open(BackendKind::Cuda, Layout::Naive));
            }
            #[test]
            #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
            fn cuda_incremental() {
                body(&mut $crate::open(BackendKind::Cuda, Layout::Incremental));
            }
            #[test]
            #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
            fn cuda_hybrid() {
                body(&mut $crate::open(BackendKind::Cuda, Layout::Hybrid));
            }
            #[test]
            fn wgpu_naive() {
                body(&mut $crate::open(BackendKind::Wgpu, Layout::Naive));
            }
            #[test]
            fn wgpu_incremental() {
                body(&mut $crate::open(BackendKind::Wgpu, Layout::Incremental));
            }
            #[test]
            fn wgpu_hybrid() {
                body(&mut $crate::open(BackendKind::Wgpu, Layout::Hybrid));
            }
            #[test]
            fn cpu_bvh() {
                body(&mut $crate::open(BackendKind::Cpu, Layout::Bvh));
            }
            #[test]
            #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
            fn cuda_bvh() {
                body(&mut $crate::open(BackendKind::Cuda, Layout::Bvh));
            }
            #[test]
            fn wgpu_bvh() {
                body(&mut $crate::open(BackendKind::Wgpu, Layout::Bvh));
            }
        }
    };
}

pub mod scenes {
    //! Scenes built in code for the cross-backend tests.
    use glam::DVec3;
    use strata::scene::{Camera, Light, Scene, Sphere};

    /// A small deterministic pseudo-random sequence in [0, 1) (no dependency needed).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// `n` spheres (reflective, some specular, some overlapping) over a huge mirror floor
    /// sphere, `lights` point lights, a coloured background: silhouettes, shadow edges,
    /// mirror chains, misses and rays leaving spheres from inside all in one image.
    pub fn field(width: u32, height: u32, bounces: u32, n: usize, lights: usize) -> Scene {
        let mut seed = 0x5eed_u64 + n as u64 * 31 + lights as u64;
        let mut spheres = vec![Sphere {
            center: DVec3::new(0.0, -1001.0, 0.0),
            radius: 1000.0,
            color: DVec3::new(0.6, 0.6, 0.6),
            alpha: 0.4,
            specular: 0.0,
            shininess: 32.0,
            transmission: 0.0,
            ior: 1.5,
        }];
        for k in 0..n {
            let mut r = || lcg(&mut seed);
            spheres.push(Sphere {
                center: DVec3::new(r() * 10.0 - 5.0, r() * 3.0 - 0.5, r() * 10.0 - 5.0),
                radius: 0.2 + r() * 0.8,
                color: DVec3::new(r(), r(), r()),
                alpha: if k % 3 == 0 { 0.0 } else { r() * 0.9 },
                specular: if k % 2 == 0 { r() } else { 0.0 },
                shininess: 4.0 + r() * 60.0,
                transmission: 0.0,
                ior: 1.5,
            });
        }
        let lights = (0..lights)
            .map(|k| {
                let a = k as f64 * 2.399;
                Light {
                    position: DVec3::new(8.0 * a.cos(), 6.0 + (k % 3) as f64, 8.0 * a.sin() - 4.0),
                    color: DVec3::splat(0.9 / lights.max(1) as f64 + 0.1),
                }
            })
            .collect();
        Scene {
            width,
            height,
            camera: Camera {
                position: DVec3::new(0.0, 3.0, -13.0),
                look_at: DVec3::new(0.0, 0.0, 0.0),
                up: DVec3::Y,
                fov_y_deg: 55.0,
            },
            max_bounces: bounces,
            background: DVec3::new(0.2, 0.3, 0.5),
            ambient: DVec3::splat(0.1),
            lights,
            spheres,
        }
    }
    /// `n` small random spheres filling the view (uniform in a box before the camera, so
    /// the nearest sphere of a pixel is as likely a late index as an early one), `lights`
    /// lights, some spheres reflective: where a backend stops folding the sphere list
    /// early, many pixels show it.
    pub fn random_spheres(width: u32, height: u32, bounces: u32, n: usize, lights: usize) -> Scene {
        let mut seed = 0x0b5e_55ed_u64 ^ n as u64;
        // Radius so that about 2 spheres cover a point of the view per unit of depth.
        let radius = (20.0 * 20.0 * 2.0 / (std::f64::consts::PI * n as f64)).sqrt();
        let spheres = (0..n)
            .map(|k| {
                let mut r = || lcg(&mut seed);
                Sphere {
                    center: DVec3::new(r() * 20.0 - 10.0, r() * 20.0 - 10.0, r() * 20.0),
                    radius: radius * (0.5 + r()),
                    color: DVec3::new(r(), r(), r()),
                    alpha: if k % 4 == 0 { 0.5 } else { 0.0 },
                    specular: if k % 2 == 0 { r() } else { 0.0 },
                    shininess: 4.0 + r() * 60.0,
                    transmission: 0.0,
                    ior: 1.5,
                }
            })
            .collect();
        let count = lights;
        let lights = (0..lights)
            .map(|k| {
                let a = k as f64 * 2.399;
                Light {
                    position: DVec3::new(15.0 * a.cos(), 15.0 * a.sin(), -20.0),
                    color: DVec3::splat(1.0 / count as f64),
                }
            })
            .collect();
        Scene {
            width,
            height,
            camera: Camera {
                position: DVec3::new(0.0, 0.0, -25.0),
                look_at: DVec3::new(0.0, 0.0, 0.0),
                up: DVec3::Y,
                fov_y_deg: 40.0,
            },
            max_bounces: bounces,
            background: DVec3::new(0.2, 0.3, 0.5),
            ambient: DVec3::splat(0.3),
            lights,
            spheres,
        }
    }
}

/// The scenes folder: `STRATA_SCENES` where set (the GPU machine's package), else the
/// repository's scenes/.
pub fn scene_dir() -> std::path::PathBuf {
    std::env::var_os("STRATA_SCENES")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes"))
}

/// The *.toml files of `dir`, sorted.
pub fn toml_files(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// Every scene file of scenes/ (paper51 among them), sorted. STRATA_SCENES overrides the
/// folder: ci/gpu-check.sh runs prebuilt test binaries away from their checkout.
pub fn scene_files() -> Vec<std::path::PathBuf> {
    let dir = scene_dir();
    let files = toml_files(&dir);
    assert!(
        files.iter().any(|p| p.ends_with("paper51.toml")),
        "paper51.toml missing from {dir:?}"
    );
    files
}

/// The scene file `name` of scenes/ (found as [`scene_files`] finds them), loaded.
pub fn scene_named(name: &str) -> strata::scene::Scene {
    let path = scene_files()
        .into_iter()
        .find(|p| p.file_name().is_some_and(|f| f == name))
        .unwrap_or_else(|| panic!("scenes/{name} is missing"));
    strata::scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// [`scene_named`] at `width` x `height`: the same view, fewer pixels (quick on lavapipe
/// and the CPU).
pub fn scene_file(name: &str, width: u32, height: u32) -> strata::scene::Scene {
    let mut scene = scene_named(name);
    (scene.width, scene.height) = (width, height);
    scene
}

/// Every channel of every pixel of `image` as its bits (== would take -0 for 0).
pub fn image_bits(image: &strata::image_io::Image) -> Vec<u32> {
    image.pixels.iter().flatten().map(|c| c.to_bits()).collect()
}

/// How many of the channels of two `image_bits` differ.
pub fn differing(a: &[u32], b: &[u32]) -> usize {
    a.iter().zip(b).filter(|(a, b)| a != b).count()
}

/// Whether two images are the same size and hold the same bits.
pub fn same_bits(a: &strata::image_io::Image, b: &strata::image_io::Image) -> bool {
    (a.width, a.height) == (b.width, b.height) && image_bits(a) == image_bits(b)
}

/// Renders `scene` (at its max_bounces) on the CPU layered backend.
pub fn cpu_render(scene: &strata::scene::Scene) -> strata::image_io::Image {
    let gpu = strata::scene::gpu::GpuScene::new(scene, scene.max_bounces);
    open(BackendKind::Cpu, Layout::Naive).render(&gpu).unwrap()
}

/// Asserts at least `min_within_1` of the pixels within 1/255 of `reference`, printing
/// the figures either way.
pub fn assert_close(
    what: &str,
    image: &strata::image_io::Image,
    reference: &strata::image_io::Image,
    min_within_1: f64,
    max_abs: f64,
) {
    let c = strata::metrics::Comparison::new(image, reference).unwrap();
    eprintln!("{what}: {c}");
    assert!(
        c.within_1 >= min_within_1 && c.max_abs <= max_abs,
        "{what}: {:.4}% of pixels within 1/255 (need {:.4}%), max diff {} (allowed {max_abs})",
        c.within_1 * 100.0,
        min_within_1 * 100.0,
        c.max_abs
    );
}
