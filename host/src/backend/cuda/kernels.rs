//! The kernel registry: the shipped PTX is loaded once per backend and every kernel is
//! looked up at start into [`Kernels`], so a missing or renamed entry point fails when
//! the backend opens, not in the middle of a render (candle's cuda_backend habit).

use std::sync::Arc;

use cudarc::driver::sys::CUresult;
use cudarc::driver::{CudaContext, CudaFunction, CudaModule};
use cudarc::nvrtc::Ptx;

use super::error::CudaError;

/// kernels-ptx/src/entry.rs compiled by ci/build-ptx.sh (which checks it is current).
pub const PTX: &str = include_str!("../../../../kernels-ptx/ptx/strata_kernels.ptx");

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

/// Parameters of `kernel`'s `.entry` in the shipped PTX (None when it is not there): the
/// launches check it against the buffers they pass, since the driver cannot.
pub fn ptx_arity(kernel: &str) -> Option<usize> {
    let head = format!(".entry {kernel}(");
    let start = PTX.find(&head)? + head.len();
    let sig = &PTX[start..start + PTX[start..].find(')')?];
    Some(sig.matches(".param").count())
}

/// The buffers the host passes to each kernel (mod.rs), checked against the PTX's own
/// parameter lists when the module loads and by a test without a GPU.
pub const ARITY: [(&str, usize); 30] = [
    ("camera", 2),
    ("intersect_naive", 4),
    ("intersect_incremental", 4),
    ("intersect_hybrid", 4),
    ("shadows", 5),
    ("lighting", 7),
    ("lighting_nospec", 7),
    ("reflect", 4),
    ("lerp", 3),
    ("quantize", 3),
    ("bounce_fused", 5),
    ("bounce_fused_nospec", 5),
    ("intersect_bvh", 8),
    ("shadows_bvh", 8),
    ("accumulate", 3),
    ("mega", 5),
    ("compact_all", 3),
    ("compact_listed", 4),
    ("intersect_naive_listed", 5),
    ("intersect_incremental_listed", 5),
    ("intersect_hybrid_listed", 5),
    ("intersect_bvh_listed", 9),
    ("shadows_listed", 6),
    ("shadows_bvh_listed", 9),
    ("lighting_listed", 8),
    ("lighting_listed_nospec", 8),
    ("reflect_listed", 5),
    ("lerp_listed", 4),
    ("bounce_fused_listed", 6),
    ("bounce_fused_listed_nospec", 6),
];

/// The host's parameter count of `kernel`.
pub fn host_arity(kernel: &str) -> Option<usize> {
    ARITY.iter().find(|(k, _)| *k == kernel).map(|(_, n)| *n)
}

/// Every entry point of kernels-ptx/src/entry.rs.
pub struct Kernels {
    pub camera: CudaFunction,
    pub intersect_naive: CudaFunction,
    pub intersect_incremental: CudaFunction,
    pub intersect_hybrid: CudaFunction,
    pub shadows: CudaFunction,
    pub lighting: CudaFunction,
    /// `lighting` without the highlight term, for a plan without specular.
    pub lighting_nospec: CudaFunction,
    pub reflect: CudaFunction,
    pub lerp: CudaFunction,
    pub quantize: CudaFunction,
    pub bounce_fused: CudaFunction,
    /// `bounce_fused` without the highlight term.
    pub bounce_fused_nospec: CudaFunction,
    pub intersect_bvh: CudaFunction,
    pub shadows_bvh: CudaFunction,
    pub accumulate: CudaFunction,
    pub mega: CudaFunction,
    /// `--compact on`: the compaction and the stages over a work list.
    pub listed: Listed,
    /// Kept so the functions stay valid (cudarc also holds it through each function).
    _module: Arc<CudaModule>,
}

/// The `*_listed` entry points and the two compactions (`compact_listed` is `compact`).
pub struct Listed {
    pub compact_all: CudaFunction,
    pub compact: CudaFunction,
    pub intersect_naive: CudaFunction,
    pub intersect_incremental: CudaFunction,
    pub intersect_hybrid: CudaFunction,
    pub intersect_bvh: CudaFunction,
    pub shadows: CudaFunction,
    pub shadows_bvh: CudaFunction,
    pub lighting: CudaFunction,
    pub lighting_nospec: CudaFunction,
    pub reflect: CudaFunction,
    pub lerp: CudaFunction,
    pub bounce_fused: CudaFunction,
    pub bounce_fused_nospec: CudaFunction,
}

impl Kernels {
    /// Loads the PTX (the driver JIT-compiles it for this GPU) and looks up every kernel.
    pub fn load(ctx: &Arc<CudaContext>, driver_version: &str) -> Result<Kernels, CudaError> {
        let module = ctx.load_module(Ptx::from_src(PTX)).map_err(|source| {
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
        for (kernel, n) in ARITY {
            if ptx_arity(kernel) != Some(n) {
                return Err(CudaError::Arity {
                    kernel,
                    passed: n,
                    expected: ptx_arity(kernel),
                });
            }
        }
        let f = |kernel: &'static str| {
            module
                .load_function(kernel)
                .map_err(|source| CudaError::MissingKernel { kernel, source })
        };
        Ok(Kernels {
            camera: f("camera")?,
            intersect_naive: f("intersect_naive")?,
            intersect_incremental: f("intersect_incremental")?,
            intersect_hybrid: f("intersect_hybrid")?,
            shadows: f("shadows")?,
            lighting: f("lighting")?,
            lighting_nospec: f("lighting_nospec")?,
            reflect: f("reflect")?,
            lerp: f("lerp")?,
            quantize: f("quantize")?,
            bounce_fused: f("bounce_fused")?,
            bounce_fused_nospec: f("bounce_fused_nospec")?,
            intersect_bvh: f("intersect_bvh")?,
            shadows_bvh: f("shadows_bvh")?,
            accumulate: f("accumulate")?,
            mega: f("mega")?,
            listed: Listed {
                compact_all: f("compact_all")?,
                compact: f("compact_listed")?,
                intersect_naive: f("intersect_naive_listed")?,
                intersect_incremental: f("intersect_incremental_listed")?,
                intersect_hybrid: f("intersect_hybrid_listed")?,
                intersect_bvh: f("intersect_bvh_listed")?,
                shadows: f("shadows_listed")?,
                shadows_bvh: f("shadows_bvh_listed")?,
                lighting: f("lighting_listed")?,
                lighting_nospec: f("lighting_listed_nospec")?,
                reflect: f("reflect_listed")?,
                lerp: f("lerp_listed")?,
                bounce_fused: f("bounce_fused_listed")?,
                bounce_fused_nospec: f("bounce_fused_listed_nospec")?,
            },
            _module: module,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The host's launches (mod.rs) pass these many buffers; a kernel whose signature
    /// changed in kernels-ptx without the host following fails here, without a GPU.
    #[test]
    fn shipped_ptx_has_every_kernel_with_the_host_arity() {
        for (k, n) in ARITY {
            assert_eq!(ptx_arity(k), Some(n), "kernel {k}");
        }
        assert_eq!(ptx_arity("nonexistent"), None);
        assert!(PTX.contains(".target sm_70"));
    }
}
