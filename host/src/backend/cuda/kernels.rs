//! The kernels of the registry (kernels-ptx's `registry::KERNELS`): a shipped PTX module is
//! loaded once per backend and every kernel is looked up at load into [`Kernels`], so a
//! missing or renamed entry point fails when the module loads, not in the middle of a
//! render.
//!
//! Two modules hold the same entry points ([`Module`]): one built for the robust roots in
//! f32, the sphere test of every scene by default, and one that reads the test from
//! `Params`. A kernel's registers are the most that any path through it needs, so the
//! textbook and f64 forms would cost every default launch occupancy even though it never
//! runs them.

use std::sync::Arc;

use cudarc::driver::sys::CUresult;
use cudarc::driver::{CudaContext, CudaFunction, CudaModule};
use cudarc::nvrtc::Ptx;
use strata_kernels::intersect::SphereTest;
use strata_kernels::registry::{self, Kernel, Layout, Stage, Variant, KERNELS};
use strata_kernels::Params;

use super::error::CudaError;

/// kernels-ptx/src/entry.rs compiled by ci/build-ptx.sh (which checks it is current), for
/// the robust roots in f32.
pub const PTX: &str = include_str!("../../../../kernels-ptx/ptx/strata_kernels.ptx");

/// The same entry points with the sphere test read from `Params` (feature any-sphere-test).
pub const PTX_ANY_TEST: &str =
    include_str!("../../../../kernels-ptx/ptx/strata_kernels_any_test.ptx");

/// Which shipped module a launch takes its kernels from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Module {
    /// [`PTX`]: the sphere test fixed to [`SphereTest::ROBUST`].
    Robust,
    /// [`PTX_ANY_TEST`]: `--intersect textbook`, `--precision f64`.
    AnyTest,
}

impl Module {
    /// The module whose kernels run the sphere test `p` asks for.
    pub fn for_params(p: &Params) -> Module {
        match SphereTest::of(p) == SphereTest::ROBUST {
            true => Module::Robust,
            false => Module::AnyTest,
        }
    }

    pub const fn ptx(self) -> &'static str {
        match self {
            Module::Robust => PTX,
            Module::AnyTest => PTX_ANY_TEST,
        }
    }
}

/// The `.version` line of the shipped PTX, e.g. "7.0".
pub fn ptx_isa() -> &'static str {
    PTX.lines()
        .find_map(|l| l.strip_prefix(".version "))
        .map(str::trim)
        .unwrap_or("?")
}

/// The oldest CUDA driver that reads a PTX ISA version (PTX ISA x.y ships with CUDA
/// 10.x/11.x/12.x as tabled in the PTX ISA release notes).
fn driver_for_isa(isa: &str) -> &'static str {
    match isa {
        "6.0" => "9.0",
        "6.3" => "10.0",
        "6.4" => "10.1",
        "6.5" => "10.2",
        "7.0" => "11.0",
        "7.1" => "11.1",
        "7.2" => "11.2",
        "7.3" => "11.3",
        "7.4" => "11.4",
        "7.5" => "11.5",
        "7.6" => "11.6",
        "7.7" => "11.7",
        "7.8" => "11.8",
        "8.0" => "12.0",
        _ => "newer",
    }
}

/// Parameters of `kernel`'s `.entry` in the PTX text `ptx` (None when it is not there):
/// the launches check it against the buffers they pass, since the driver cannot.
pub fn ptx_arity(ptx: &str, kernel: &str) -> Option<usize> {
    let head = format!(".entry {kernel}(");
    let start = ptx.find(&head)? + head.len();
    let sig = &ptx[start..start + ptx[start..].find(')')?];
    Some(sig.matches(".param").count())
}

/// Every entry point of kernels-ptx/src/entry.rs, in the order of the registry's
/// [`KERNELS`]: a launch asks for a stage and its [`Variant`], never a name.
pub struct Kernels {
    functions: Vec<CudaFunction>,
    /// Kept so the functions stay valid (cudarc also holds it through each function).
    _module: Arc<CudaModule>,
}

impl Kernels {
    /// Loads `module` (the driver JIT-compiles it for this GPU) and looks up every kernel.
    pub fn load(
        ctx: &Arc<CudaContext>,
        driver_version: &str,
        module: Module,
    ) -> Result<Kernels, CudaError> {
        let ptx = module.ptx();
        let module = ctx.load_module(Ptx::from_src(ptx)).map_err(|source| {
            if source.0 == CUresult::CUDA_ERROR_UNSUPPORTED_PTX_VERSION {
                CudaError::DriverTooOld {
                    driver: driver_version.to_string(),
                    ptx_isa: ptx_isa().to_string(),
                    needs: driver_for_isa(ptx_isa()).to_string(),
                    source,
                }
            } else {
                CudaError::PtxLoad { source }
            }
        })?;
        let mut functions = Vec::with_capacity(KERNELS.len());
        for k in &KERNELS {
            if ptx_arity(ptx, k.name) != Some(k.params()) {
                return Err(CudaError::Arity {
                    kernel: k.name,
                    passed: k.params(),
                    expected: ptx_arity(ptx, k.name),
                });
            }
            let f = module
                .load_function(k.name)
                .map_err(|source| CudaError::MissingKernel {
                    kernel: k.name,
                    source,
                })?;
            functions.push(f);
        }
        Ok(Kernels {
            functions,
            _module: module,
        })
    }

    /// `stage`'s kernel for `v` ([`registry::kernel`]) and its function.
    pub fn get(
        &self,
        stage: Stage,
        v: Variant,
    ) -> Result<(&'static Kernel, CudaFunction), CudaError> {
        let i = registry::kernel_index(stage, v).ok_or(CudaError::NoKernel {
            stage: stage.name(),
            variant: format!("{v:?}"),
        })?;
        Ok((&KERNELS[i], self.functions[i].clone()))
    }

    /// Every kernel of `stage` on `layout` (over every pixel or a list, with or without
    /// the highlight term), with its function.
    pub fn of_layout(
        &self,
        stage: Stage,
        layout: Layout,
    ) -> impl Iterator<Item = (&'static Kernel, &CudaFunction)> {
        KERNELS
            .iter()
            .zip(&self.functions)
            .filter(move |(k, _)| k.stage == stage && k.layouts.has(layout))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The host's launches (mod.rs) pass the registry's buffers; a kernel whose signature
    /// changed in kernels-ptx without the registry following fails here, without a GPU
    /// (kernels-ptx's own test also checks that every PTX entry is in the registry).
    #[test]
    fn shipped_ptx_has_every_kernel_with_the_host_arity() {
        for m in [Module::Robust, Module::AnyTest] {
            let ptx = m.ptx();
            for k in KERNELS {
                assert_eq!(
                    ptx_arity(ptx, k.name),
                    Some(k.params()),
                    "{m:?} kernel {}",
                    k.name
                );
            }
            assert_eq!(ptx_arity(ptx, "nonexistent"), None);
            assert!(ptx.contains(".target sm_70"));
            assert_eq!(
                ptx.lines()
                    .find(|l| l.starts_with(".version "))
                    .map(|l| &l[9..]),
                Some(ptx_isa())
            );
        }
    }

    /// The default module runs the robust f32 test alone; the other reads Params (the
    /// root formulation and the arithmetic), which the f64 instructions in it show.
    #[test]
    fn modules_follow_the_sphere_test() {
        use strata_kernels::{INTERSECT_TEXTBOOK, PRECISION_F64};
        let p = Params::default();
        assert_eq!(Module::for_params(&p), Module::Robust);
        let textbook = Params {
            intersect: INTERSECT_TEXTBOOK,
            ..p
        };
        assert_eq!(Module::for_params(&textbook), Module::AnyTest);
        let wide = Params {
            test_precision: PRECISION_F64,
            ..p
        };
        assert_eq!(Module::for_params(&wide), Module::AnyTest);
        assert!(!PTX.contains("sqrt.rn.f64"));
        assert!(PTX_ANY_TEST.contains("sqrt.rn.f64"));
    }
}
