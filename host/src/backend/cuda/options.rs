//! How a CUDA backend is opened, and the debug switches read from the environment.

use strata_kernels::registry::Walk;

/// How a [`CudaBackend`] is opened. [`CudaOptions::from_env`] reads the debug switches.
#[derive(Clone, Debug)]
pub struct CudaOptions {
    /// Device ordinal.
    pub device: usize,
    /// Synchronise after every launch so a fault names its kernel (STRATA_CUDA_SYNC=1).
    pub sync: bool,
    /// Plan with at most this many bytes of device memory (tests of the out-of-memory
    /// error; STRATA_CUDA_MEMORY_LIMIT).
    pub memory_limit: Option<u64>,
    /// Force the incremental batch / hybrid prefix (tests, STRATA_CUDA_SHARED_SPHERES).
    pub shared_spheres: Option<u32>,
    /// Record a one-tile frame's launches once as a CUDA graph and replay it (default);
    /// STRATA_CUDA_GRAPH=0 launches every stage from the host, timed per stage.
    pub graph: bool,
    /// How the bvh layout's kernels walk the hierarchy (STRATA_CUDA_BVH_WALK=stack, the
    /// default, or stackless); Err holds a value that is neither, refused by `open`.
    pub bvh_walk: Result<Walk, String>,
}

impl Default for CudaOptions {
    fn default() -> Self {
        CudaOptions {
            device: 0,
            sync: false,
            memory_limit: None,
            shared_spheres: None,
            graph: true,
            bvh_walk: Ok(Walk::Stack),
        }
    }
}

impl CudaOptions {
    pub fn from_env() -> Self {
        let num = |k: &str| {
            std::env::var(k)
                .ok()
                .and_then(|v| v.trim().parse::<u64>().ok())
        };
        CudaOptions {
            device: num("STRATA_CUDA_DEVICE").unwrap_or(0) as usize,
            sync: std::env::var("STRATA_CUDA_SYNC").is_ok_and(|v| v == "1"),
            memory_limit: num("STRATA_CUDA_MEMORY_LIMIT"),
            shared_spheres: num("STRATA_CUDA_SHARED_SPHERES").map(|n| n as u32),
            graph: std::env::var("STRATA_CUDA_GRAPH").map_or(true, |v| v != "0"),
            bvh_walk: match std::env::var("STRATA_CUDA_BVH_WALK") {
                Ok(v) => Walk::from_name(v.trim()).ok_or(v),
                Err(_) => Ok(Walk::Stack),
            },
        }
    }
}
