//! The compute pipelines of the registry's stages (each stage's WGSL module, shaders.rs),
//! with bind group layouts and bind groups made from the registry's stage table
//! (`Stage::args`: binding k is the stage's k-th argument that wgpu passes).

use strata_kernels::registry::{self, Arg, Buf, Layout, Stage};

use crate::device::Gpu;
use crate::error::WgpuError;
use crate::shaders::{module_source_for, Module, LIST_DISPATCH};

/// The module and entry point of the registry's intersect or shadows on `layout`: its
/// file ([`Module::of`]) and the name of its CUDA kernel over every pixel
/// (`intersect_hybrid`, `shadows_bvh`, ...), but for shadows over the flat list:
/// shadows.wgsl has one entry, `shadows`, for the paper's three layouts (the engine
/// dispatches it over sphere ranges), where CUDA has one kernel per layout.
pub(crate) fn on_layout(stage: Stage, layout: Layout) -> (Module, &'static str) {
    let module = Module::of(stage, layout);
    if stage == Stage::Shadows && layout.is_paper() {
        return (module, "shadows");
    }
    let kernel = registry::kernel(stage, registry::Variant::of(layout));
    (
        module,
        kernel.expect("in the registry on every layout").name,
    )
}

/// The fused stage's file ([`Module::of`]) and entry point (bounce_fused.wgsl has one
/// entry per layout of the sphere list; CUDA's one kernel serves them all). The naive
/// layout's is culled per subgroup (packet.wgsl) where the adapter has `subgroups`.
pub(crate) fn fused_stage(layout: Layout, subgroups: bool) -> (Module, &'static str) {
    let module = Module::of(Stage::BounceFused, layout);
    let entry = match layout {
        Layout::Naive if subgroups => "bounce_fused_packet",
        Layout::Naive => "bounce_fused_naive",
        Layout::Incremental => "bounce_fused_incremental",
        Layout::Hybrid => "bounce_fused_hybrid",
        Layout::Bvh => "bounce_fused_bvh",
    };
    (module, entry)
}

pub(crate) struct Pipelines {
    pub(crate) camera: wgpu::ComputePipeline,
    pub(crate) intersect: wgpu::ComputePipeline,
    pub(crate) shadows: wgpu::ComputePipeline,
    pub(crate) lighting: wgpu::ComputePipeline,
    /// lighting.wgsl with the override constant SPECULAR = false: no highlight term, for
    /// a scene without a sphere of specular > 0 ([`Engine::specialise`]).
    pub(crate) lighting_nospec: wgpu::ComputePipeline,
    pub(crate) reflect: wgpu::ComputePipeline,
    pub(crate) lerp: wgpu::ComputePipeline,
    pub(crate) accumulate: wgpu::ComputePipeline,
    /// Made on the first `--pipeline mega` frame (most engines never run it).
    pub(crate) mega: Option<wgpu::ComputePipeline>,
    /// The fused stage of the engine's layout without and with the highlight term
    /// (indexed by `specular`), each made on the first fused bounce that needs it.
    pub(crate) fused: [Option<wgpu::ComputePipeline>; 2],
    pub(crate) quantize: wgpu::ComputePipeline,
    /// The stages made on their first dispatch (`Engine::pipeline_on_use`): those over the
    /// image alone (`Stage::texel`) and the tree's; a stage added this way needs no field
    /// here.
    pub(crate) on_use: std::collections::HashMap<Stage, wgpu::ComputePipeline>,
}

/// The pipelines of `--compact on` (shaders/compact.wgsl and each stage's module over
/// the work list at group 1, shaders.rs).
pub(crate) struct Listed {
    pub(crate) intersect: wgpu::ComputePipeline,
    pub(crate) shadows: wgpu::ComputePipeline,
    pub(crate) lighting: wgpu::ComputePipeline,
    /// With SPECULAR = false, as `Pipelines::lighting_nospec`.
    pub(crate) lighting_nospec: wgpu::ComputePipeline,
    pub(crate) reflect: wgpu::ComputePipeline,
    pub(crate) lerp: wgpu::ComputePipeline,
    /// The first bounce's compaction, over every pixel.
    pub(crate) compact_all: wgpu::ComputePipeline,
    /// A later bounce's, over a work list.
    pub(crate) compact: wgpu::ComputePipeline,
    pub(crate) list_dispatch: wgpu::ComputePipeline,
    /// As `Pipelines::fused`, over a work list.
    pub(crate) fused: [Option<wgpu::ComputePipeline>; 2],
}

/// Group 0 of `module`'s pipelines: binding k the k-th of the registry's arguments that
/// wgpu passes ([`Module::args`]).
pub(crate) fn bindings(module: Module) -> impl Iterator<Item = (u32, Arg)> {
    module.args().enumerate().map(|(k, a)| (k as u32, a))
}

/// compact.wgsl's `list_dispatch`: its bindings follow compact's.
pub(crate) fn list_dispatch_bindings(compact: Module) -> impl Iterator<Item = (u32, Arg)> {
    let after = compact.args().count() as u32;
    (after..).zip(LIST_DISPATCH)
}

/// A bind group of `pipeline`'s group 0 for `module`: each binding the buffer `get` gives
/// for its argument.
pub(crate) fn bind<'a>(
    gpu: &Gpu,
    pipeline: &wgpu::ComputePipeline,
    module: Module,
    get: impl Fn(Buf) -> Option<wgpu::BindingResource<'a>>,
) -> wgpu::BindGroup {
    bind_at(gpu, pipeline, module.name(), bindings(module), get)
}

pub(crate) fn bind_at<'a>(
    gpu: &Gpu,
    pipeline: &wgpu::ComputePipeline,
    label: &'static str,
    bindings: impl Iterator<Item = (u32, Arg)>,
    get: impl Fn(Buf) -> Option<wgpu::BindingResource<'a>>,
) -> wgpu::BindGroup {
    let entries: Vec<_> = bindings
        .map(|(binding, a)| wgpu::BindGroupEntry {
            binding,
            resource: get(a.buf)
                .unwrap_or_else(|| panic!("{label}: no {} buffer to bind", a.buf.name())),
        })
        .collect();
    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    })
}

/// The bind group layout of `bindings`, as the registry declares them.
pub(crate) fn group_layout(
    gpu: &Gpu,
    label: &'static str,
    bindings: impl Iterator<Item = (u32, Arg)>,
) -> wgpu::BindGroupLayout {
    let entries: Vec<_> = bindings
        .map(|(binding, a)| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match a.buf.uniform() {
                    true => wgpu::BufferBindingType::Uniform,
                    false => wgpu::BufferBindingType::Storage {
                        read_only: !a.write,
                    },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    gpu.device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        })
}

/// The compute pipeline of `entry` in `module` (over the work list at group 1 when
/// `listed`), its bind group layouts the registry's ([`group_layout`]), or the validation
/// error that refused it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn make_pipeline(
    gpu: &Gpu,
    shared_capacity: u32,
    listed: bool,
    module: Module,
    entry: &str,
    constants: &[(&str, f64)],
    precision: u32,
) -> Result<wgpu::ComputePipeline, WgpuError> {
    let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let name = module.name();
    let source = module_source_for(module, shared_capacity, listed, precision, gpu.subgroups);
    let shader = gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(name),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
    let group0 = match entry {
        "list_dispatch" => group_layout(gpu, name, list_dispatch_bindings(module)),
        _ => group_layout(gpu, name, bindings(module)),
    };
    // The work list a listed module reads (shaders.rs, LISTED).
    let work = [(0, LIST_DISPATCH[0])];
    let group1 = listed.then(|| group_layout(gpu, "work list", work.into_iter()));
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = [Some(&group0), group1.as_ref()]
        .into_iter()
        .take(1 + listed as usize)
        .collect();
    let layout = gpu
        .device
        .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(name),
            bind_group_layouts: &groups,
            immediate_size: 0,
        });
    let pipeline = gpu
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(name),
            layout: Some(&layout),
            module: &shader,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            cache: None,
        });
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(WgpuError::Pipeline {
            stage: name,
            message: e.to_string(),
        }),
        None => Ok(pipeline),
    }
}

impl Listed {
    pub(crate) fn lighting_for(&self, specular: bool) -> &wgpu::ComputePipeline {
        match specular {
            true => &self.lighting,
            false => &self.lighting_nospec,
        }
    }
}

impl Listed {
    pub(crate) fn new(
        gpu: &Gpu,
        layout: Layout,
        shared_capacity: u32,
        precision: u32,
    ) -> Result<Self, WgpuError> {
        let make = |listed, module, entry| {
            make_pipeline(gpu, shared_capacity, listed, module, entry, &[], precision)
        };
        let m = |stage| Module::of(stage, layout);
        Ok(Listed {
            intersect: {
                let (module, entry) = on_layout(Stage::Intersect, layout);
                make(true, module, entry)?
            },
            shadows: {
                let (module, entry) = on_layout(Stage::Shadows, layout);
                make(true, module, entry)?
            },
            lighting: make(true, m(Stage::Lighting), "lighting")?,
            lighting_nospec: make_pipeline(
                gpu,
                shared_capacity,
                true,
                m(Stage::Lighting),
                "lighting",
                &[("SPECULAR", 0.0)],
                precision,
            )?,
            reflect: make(true, m(Stage::Reflect), "reflect")?,
            lerp: make(true, m(Stage::Lerp), "lerp")?,
            compact_all: make(false, m(Stage::Compact), "compact")?,
            compact: make(true, m(Stage::Compact), "compact")?,
            list_dispatch: make(false, m(Stage::Compact), "list_dispatch")?,
            fused: [None, None],
        })
    }
}

impl Pipelines {
    /// The pipeline of `stage`'s entry point `entry`, its module built behind the shared
    /// declarations.
    pub(crate) fn make(
        gpu: &Gpu,
        module: Module,
        entry: &str,
        shared_capacity: u32,
        precision: u32,
        constants: &[(&str, f64)],
    ) -> Result<wgpu::ComputePipeline, WgpuError> {
        make_pipeline(
            gpu,
            shared_capacity,
            false,
            module,
            entry,
            constants,
            precision,
        )
    }

    pub(crate) fn new(
        gpu: &Gpu,
        layout: Layout,
        shared_capacity: u32,
        precision: u32,
    ) -> Result<Self, WgpuError> {
        let make_with = |stage: Stage, entry: &str, constants: &[(&str, f64)]| {
            let module = Module::of(stage, layout);
            Self::make(gpu, module, entry, shared_capacity, precision, constants)
        };
        let make = |stage: Stage| make_with(stage, stage.name(), &[]);
        let on = |stage| {
            let (module, entry) = on_layout(stage, layout);
            Self::make(gpu, module, entry, shared_capacity, precision, &[])
        };
        Ok(Pipelines {
            camera: make(Stage::Camera)?,
            intersect: on(Stage::Intersect)?,
            shadows: on(Stage::Shadows)?,
            lighting: make(Stage::Lighting)?,
            lighting_nospec: make_with(Stage::Lighting, "lighting", &[("SPECULAR", 0.0)])?,
            reflect: make(Stage::Reflect)?,
            lerp: make(Stage::Lerp)?,
            accumulate: make(Stage::Accumulate)?,
            mega: None,
            fused: [None, None],
            quantize: make(Stage::Quantize)?,
            on_use: Default::default(),
        })
    }

    pub(crate) fn lighting_for(&self, specular: bool) -> &wgpu::ComputePipeline {
        match specular {
            true => &self.lighting,
            false => &self.lighting_nospec,
        }
    }

    pub(crate) fn get(&self, stage: Stage) -> &wgpu::ComputePipeline {
        match stage {
            Stage::Camera => &self.camera,
            // On the bvh layout, its own modules' pipelines.
            Stage::Intersect => &self.intersect,
            Stage::Shadows => &self.shadows,
            Stage::Lighting => &self.lighting,
            Stage::Reflect => &self.reflect,
            Stage::Lerp => &self.lerp,
            Stage::Accumulate => &self.accumulate,
            Stage::Mega => self.mega.as_ref().expect("made before its first dispatch"),
            Stage::Quantize => &self.quantize,
            // The stages made on first use, each before its first dispatch (compact's
            // pipelines are the listed ones; the fused stage is dispatched by fused_bounce).
            s => self
                .on_use
                .get(&s)
                .unwrap_or_else(|| panic!("no pipeline of {} here", s.name())),
        }
    }
}
