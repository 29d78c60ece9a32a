//! Adapter choice, the device, and how its asynchronous failures reach the caller: a
//! device-lost callback and an uncaptured-error handler record what happened (wgpu's
//! default handler panics), and every submission checks both.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::error::WgpuError;

/// What `strata devices` shows of an adapter.
#[derive(Clone, Debug)]
pub struct AdapterSummary {
    pub name: String,
    pub device_type: wgpu::DeviceType,
    pub backend: wgpu::Backend,
    pub driver: String,
}

impl AdapterSummary {
    fn of(info: &wgpu::AdapterInfo) -> Self {
        AdapterSummary {
            name: info.name.clone(),
            device_type: info.device_type,
            backend: info.backend,
            driver: format!("{} {}", info.driver, info.driver_info)
                .trim()
                .to_string(),
        }
    }

    /// A real GPU (what `--backend auto` prefers over the CPU backend).
    pub fn is_gpu(&self) -> bool {
        matches!(
            self.device_type,
            wgpu::DeviceType::DiscreteGpu | wgpu::DeviceType::IntegratedGpu
        )
    }
}

impl std::fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({:?}, {:?}, {})",
            self.name, self.device_type, self.backend, self.driver
        )
    }
}

/// Which adapter to open.
#[derive(Clone, Debug, Default)]
pub struct AdapterChoice {
    /// Only discrete or integrated GPUs (`--backend auto`: a CPU adapter such as lavapipe is
    /// no better than the CPU backend).
    pub gpu_only: bool,
    /// Only adapters whose name contains this (case-insensitive; the host sets it from
    /// STRATA_WGPU_ADAPTER).
    pub name_contains: Option<String>,
    /// The adapter at this index of [`list_adapters`] (as `strata devices` numbers them,
    /// `--devices`), in place of the filters above.
    pub index: Option<usize>,
}

/// The process's one instance. Opening a Vulkan instance per backend made NVIDIA's driver
/// report no physical device once many had been made and dropped in one process (the
/// wgpu test binary, its backends opened from parallel threads); one shared instance is
/// also what wgpu recommends.
fn instance() -> &'static wgpu::Instance {
    static INSTANCE: std::sync::OnceLock<wgpu::Instance> = std::sync::OnceLock::new();
    // from_env: WGPU_BACKEND and friends still work for whoever needs to force a backend.
    INSTANCE.get_or_init(|| {
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
    })
}

/// Preference order: discrete, integrated, virtual, CPU, other.
fn rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

/// Every adapter wgpu finds, best first.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let mut all: Vec<_> = pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
        .iter()
        .map(|a| AdapterSummary::of(&a.get_info()))
        .collect();
    all.sort_by_key(|a| rank(a.device_type));
    all
}

/// The device the engine asks `adapter` for: every limit the adapter has (tiles and the
/// workgroup cache are sized from these, so the defaults would waste a large GPU), and
/// timestamp queries (where `want_timestamps`), SHADER_F64 and SUBGROUP where it has them.
/// A caller that opens the device itself (the viewer, to present on it) asks for this one.
pub fn device_descriptor(
    adapter: &wgpu::Adapter,
    want_timestamps: bool,
) -> wgpu::DeviceDescriptor<'static> {
    let offered = adapter.features();
    let mut features = wgpu::Features::empty();
    for (wanted, feature) in [
        (want_timestamps, wgpu::Features::TIMESTAMP_QUERY),
        (true, wgpu::Features::SHADER_F64),
        (true, wgpu::Features::SUBGROUP),
    ] {
        if wanted && offered.contains(feature) {
            features |= feature;
        }
    }
    wgpu::DeviceDescriptor {
        label: Some("strata"),
        required_features: features,
        required_limits: adapter.limits(),
        ..Default::default()
    }
}

/// State the device's callbacks write and each submission reads.
#[derive(Default)]
struct Faults {
    lost: Option<(String, String)>,
    error: Option<String>,
}

/// An open device and the record of its faults.
pub struct Gpu {
    pub info: AdapterSummary,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub limits: wgpu::Limits,
    /// Timestamp queries on compute passes, when the adapter has them.
    pub timestamps: bool,
    /// f64 in shaders (SHADER_F64), which `--precision f64` needs; requested whenever
    /// the adapter has it.
    pub shader_f64: bool,
    /// Subgroup operations (SUBGROUP), which the fused bounce's culling uses
    /// (packet.wgsl); requested whenever the adapter has them.
    pub subgroups: bool,
    faults: Arc<Mutex<Faults>>,
}

impl Gpu {
    pub fn open(choice: &AdapterChoice, want_timestamps: bool) -> Result<Gpu, WgpuError> {
        if let Some(i) = choice.index {
            let mut all: Vec<wgpu::Adapter> =
                pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()));
            // The order of list_adapters: enumeration order, stably sorted by rank.
            all.sort_by_key(|a| rank(a.get_info().device_type));
            let count = all.len();
            let adapter = all.into_iter().nth(i).ok_or_else(|| {
                WgpuError::NoAdapter(format!(" at index {i} (there are {count})"))
            })?;
            return Self::open_adapter(adapter, want_timestamps);
        }
        let name = choice.name_contains.as_ref().map(|s| s.to_lowercase());
        let mut adapters: Vec<wgpu::Adapter> =
            pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
                .into_iter()
                .filter(|a| {
                    let info = AdapterSummary::of(&a.get_info());
                    (!choice.gpu_only || info.is_gpu())
                        && name
                            .as_ref()
                            .is_none_or(|n| info.name.to_lowercase().contains(n))
                })
                .collect();
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        let Some(adapter) = adapters.into_iter().next() else {
            let mut why = String::new();
            if choice.gpu_only {
                why.push_str(" of type discrete or integrated GPU");
            }
            if let Some(n) = &name {
                why.push_str(&format!(" named like {n:?}"));
            }
            if !choice.gpu_only {
                why.push_str(
                    " (on a machine without a GPU, install Mesa's Vulkan CPU driver: \
                     apt-get install mesa-vulkan-drivers)",
                );
            }
            return Err(WgpuError::NoAdapter(why));
        };
        Self::open_adapter(adapter, want_timestamps)
    }

    fn open_adapter(adapter: wgpu::Adapter, want_timestamps: bool) -> Result<Gpu, WgpuError> {
        let info = AdapterSummary::of(&adapter.get_info());
        let descriptor = device_descriptor(&adapter, want_timestamps);
        let (device, queue) =
            pollster::block_on(adapter.request_device(&descriptor)).map_err(|source| {
                WgpuError::RequestDevice {
                    adapter: info.to_string(),
                    source,
                }
            })?;
        Ok(Self::on_device(&adapter, device, queue))
    }

    /// The engine's view of `device`, opened on `adapter` with (at least) the features
    /// and limits of [`device_descriptor`]; what the device lacks of them is not used.
    pub(crate) fn on_device(
        adapter: &wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
    ) -> Gpu {
        let info = AdapterSummary::of(&adapter.get_info());
        let features = device.features();
        let limits = device.limits();
        let timestamps = features.contains(wgpu::Features::TIMESTAMP_QUERY);
        let shader_f64 = features.contains(wgpu::Features::SHADER_F64);
        let subgroups = features.contains(wgpu::Features::SUBGROUP);
        let faults = Arc::new(Mutex::new(Faults::default()));
        let f = faults.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut f) = f.lock() {
                let message = if message.is_empty() {
                    "the driver gave no message".to_string()
                } else {
                    message
                };
                f.lost.get_or_insert((format!("{reason:?}"), message));
            }
        });
        let f = faults.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut f) = f.lock() {
                f.error.get_or_insert(e.to_string());
            }
        }));
        Gpu {
            info,
            device,
            queue,
            limits,
            timestamps,
            shader_f64,
            subgroups,
            faults,
        }
    }

    /// The first fault recorded since the last check, as an error.
    pub fn check(&self, during: &'static str) -> Result<(), WgpuError> {
        // A lost device's callback runs when the device is polled: poll, so a loss is
        // reported as the loss rather than as the invalid objects it leaves behind.
        let _ = self.device.poll(wgpu::PollType::Poll);
        let mut f = self.faults.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((reason, message)) = f.lost.clone() {
            return Err(WgpuError::DeviceLost { reason, message });
        }
        if let Some(message) = f.error.take() {
            return Err(WgpuError::Device { during, message });
        }
        Ok(())
    }

    /// Blocks until the queue is idle, then checks for faults.
    pub fn wait(&self, during: &'static str) -> Result<(), WgpuError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                // A generous bound, so a hung driver gives an error rather than a hang.
                timeout: Some(Duration::from_secs(600)),
            })
            .map_err(|source| WgpuError::Poll { during, source })?;
        self.check(during)
    }

    /// A buffer of `bytes` bytes, refused with a clear error when it exceeds the adapter's
    /// limits (max_buffer_size; max_storage_buffer_binding_size for a storage buffer), and
    /// created inside an out-of-memory error scope.
    pub fn buffer(
        &self,
        name: &'static str,
        bytes: u64,
        usage: wgpu::BufferUsages,
    ) -> Result<wgpu::Buffer, WgpuError> {
        let too_large = |limit_name, limit| WgpuError::BufferTooLarge {
            buffer: name,
            bytes,
            limit_name,
            limit,
        };
        if bytes > self.limits.max_buffer_size {
            return Err(too_large("max_buffer_size", self.limits.max_buffer_size));
        }
        if usage.contains(wgpu::BufferUsages::STORAGE)
            && bytes > self.limits.max_storage_buffer_binding_size
        {
            return Err(too_large(
                "max_storage_buffer_binding_size",
                self.limits.max_storage_buffer_binding_size,
            ));
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(name),
            size: bytes,
            usage,
            mapped_at_creation: false,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(WgpuError::Allocation {
                buffer: name,
                bytes,
                message: e.to_string(),
            });
        }
        Ok(buffer)
    }
}
