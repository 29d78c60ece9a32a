//! Shared helpers of the cross-backend tests: [`backend_test!`] runs one test body on
//! every backend (candle's test_device! habit), so a new backend gets every test at once.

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

/// `backend_test!(name, |backend| { ... });` defines `name::cpu`, `name::cuda_naive`,
/// `name::cuda_incremental`, `name::cuda_hybrid` (ignored without a GPU), and
/// `name::wgpu_naive`, `name::wgpu_incremental`, `name::wgpu_hybrid`, each running the
/// body with that backend as `&mut AnyBackend`. The wgpu arms are not ignored: CI runs them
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
        }
    };
}
