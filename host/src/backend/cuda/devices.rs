//! The CUDA driver's version and GPUs, read without creating a context.

use cudarc::driver::sys;

use super::error::Context;
use super::CudaError;

/// The CUDA version number of the driver as "major.minor".
pub(super) fn driver_version() -> Result<String, CudaError> {
    let mut v = 0;
    // SAFETY: cuDriverGetVersion writes one int; libcuda was found before this is called.
    unsafe { sys::cuDriverGetVersion(&mut v) }
        .result()
        .ctx("cuDriverGetVersion")?;
    Ok(format!("{}.{}", v / 1000, (v % 1000) / 10))
}

/// One CUDA GPU as `strata devices` lists it.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub ordinal: usize,
    pub name: String,
    pub compute: (i32, i32),
    pub memory: u64,
    /// Whether the strata kernels run on it (Volta, 7.0, or newer).
    pub supported: bool,
}

/// The driver's CUDA version and its GPUs, without creating a context; an error says why
/// there are none (no libcuda, no device).
pub fn list_devices() -> Result<(String, Vec<DeviceInfo>), CudaError> {
    // SAFETY: only tries to dlopen the library; cudarc panics later without it.
    if !unsafe { sys::is_culib_present() } {
        return Err(CudaError::NoDriver);
    }
    use cudarc::driver::result::{self, device};
    result::init().map_err(|e| CudaError::NoDevice(format!("cuInit: {e}")))?;
    let driver = driver_version()?;
    let count = device::get_count().ctx("cuDeviceGetCount")?;
    let mut out = Vec::new();
    for ordinal in 0..count.max(0) as usize {
        let dev = device::get(ordinal as i32).ctx(format!("cuDeviceGet({ordinal})"))?;
        let attr = |a| {
            // SAFETY: `dev` is a device handle the driver just returned.
            unsafe { device::get_attribute(dev, a) }.ctx("cuDeviceGetAttribute")
        };
        use sys::CUdevice_attribute::*;
        let compute = (
            attr(CU_DEVICE_ATTRIBUTE_COMPUTE_CAPABILITY_MAJOR)?,
            attr(CU_DEVICE_ATTRIBUTE_COMPUTE_CAPABILITY_MINOR)?,
        );
        out.push(DeviceInfo {
            ordinal,
            name: device::get_name(dev).ctx("cuDeviceGetName")?,
            compute,
            // SAFETY: as above.
            memory: unsafe { device::total_mem(dev) }.ctx("cuDeviceTotalMem")? as u64,
            supported: compute.0 >= 7,
        });
    }
    Ok((driver, out))
}
