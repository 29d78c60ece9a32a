//! The stages on the engine: one compute pass per stage launch, with the frame's bind
//! groups (made on first use where they depend on a layer).

use strata_kernels::registry::{Buf, Layout, Stage};

use crate::engine::{Engine, Size};
use crate::error::WgpuError;
use crate::frame::{folding, Frame, Layer};
use crate::loops;
use crate::pipelines::{bind, fused_stage, make_pipeline, Pipelines};
use crate::shaders::Module;

impl Engine {
    pub fn camera(&mut self, f: &Frame) -> Result<(), WgpuError> {
        self.dispatch(Stage::Camera, &f.camera, f.params.tile_pixels())
    }

    pub fn intersect(&mut self, f: &Frame) -> Result<(), WgpuError> {
        for group in f.stage_groups().0 {
            self.dispatch_work(f, Stage::Intersect, group)?;
        }
        Ok(())
    }

    pub fn shadows(&mut self, f: &Frame) -> Result<(), WgpuError> {
        for group in f.stage_groups().1 {
            self.dispatch_work(f, Stage::Shadows, group)?;
        }
        Ok(())
    }

    pub fn lighting(&mut self, f: &Frame, layer: &Layer) -> Result<(), WgpuError> {
        let group = match f.active {
            None => &layer.lighting,
            Some(_) => layer
                .lighting_listed
                .as_ref()
                .expect("a frame with work lists makes its layers' listed groups"),
        };
        self.dispatch_work(f, Stage::Lighting, group)
    }

    pub fn reflect(&mut self, f: &Frame) -> Result<(), WgpuError> {
        self.dispatch_work(f, Stage::Reflect, f.stage_groups().2)
    }

    pub fn lerp(&mut self, f: &Frame, image: &Layer, layer: &Layer) -> Result<(), WgpuError> {
        let listed = match f.active {
            Some(_) => Some(self.listed.as_ref().expect("open_lists made the pipelines")),
            None => None,
        };
        let (mut cached, pipeline) = match listed {
            None => (layer.lerp.borrow_mut(), &self.pipelines.lerp),
            Some(p) => (layer.lerp_listed.borrow_mut(), &p.lerp),
        };
        if cached
            .as_ref()
            .is_none_or(|(into, _)| *into != image.texels)
        {
            let group = bind(
                &self.gpu,
                pipeline,
                Module::of(Stage::Lerp, self.layout),
                |b| folding(image, layer, b).or_else(|| f.sources.get(b)),
            );
            *cached = Some((image.texels.clone(), group));
        }
        let (_, group) = cached.as_ref().expect("set above");
        self.dispatch_work(f, Stage::Lerp, group)
    }

    /// Forward accumulation: `layer` composited under `image` (accumulate.wgsl).
    pub fn accumulate(&mut self, f: &Frame, image: &Layer, layer: &Layer) -> Result<(), WgpuError> {
        let mut cached = layer.accumulate.borrow_mut();
        if cached
            .as_ref()
            .is_none_or(|(into, _)| *into != image.texels)
        {
            let module = Module::of(Stage::Accumulate, self.layout);
            let group = bind(&self.gpu, &self.pipelines.accumulate, module, |b| {
                folding(image, layer, b).or_else(|| f.sources.get(b))
            });
            *cached = Some((image.texels.clone(), group));
        }
        let (_, group) = cached.as_ref().expect("set above");
        self.dispatch(Stage::Accumulate, group, f.params.tile_pixels())
    }

    /// The megakernel: the camera and `bounces` bounces of every tile pixel composited
    /// forward into `image` in one dispatch (mega.wgsl).
    pub fn mega(&mut self, f: &mut Frame, image: &Layer, bounces: u32) -> Result<(), WgpuError> {
        if let Some(budget) = self.loop_budget {
            let p = &f.params;
            let iterations = loops::mega_iterations(p.num_spheres, p.num_lights, bounces);
            if iterations > budget as u64 {
                return Err(WgpuError::PipelineLoopBudget {
                    pipeline: "mega",
                    iterations,
                    budget,
                });
            }
        }
        if self.pipelines.mega.is_none() {
            self.pipelines.mega = Some(Pipelines::make(
                &self.gpu,
                Module::of(Stage::Mega, self.layout),
                "mega",
                self.shared_capacity,
                self.precision,
                &[],
            )?);
        }
        if f.mega_bounces.as_ref().map(|(n, _)| *n) != Some(bounces) {
            use wgpu::BufferUsages as U;
            let buf = self
                .gpu
                .buffer("mega bounces", 16, U::STORAGE | U::COPY_DST)?;
            self.gpu
                .queue
                .write_buffer(&buf, 0, bytemuck::bytes_of(&bounces));
            f.mega_bounces = Some((bounces, buf));
        }
        let (_, count) = f.mega_bounces.as_ref().expect("set above");
        let pipeline = self.pipelines.mega.as_ref().expect("made above");
        let group = bind(
            &self.gpu,
            pipeline,
            Module::of(Stage::Mega, self.layout),
            |b| match b {
                Buf::Image => Some(image.texels.as_entire_binding()),
                Buf::Bounces => Some(count.as_entire_binding()),
                b => f.sources.get(b),
            },
        );
        self.dispatch(Stage::Mega, &group, f.params.tile_pixels())
    }

    /// Where this adapter's driver bounds shader loops and one fused-bounce invocation
    /// for `spheres` spheres and `lights` lights would run past it: the iterations and the
    /// budget (the test [`Engine::fused_bounce`] refuses by, for `--pipeline auto` to
    /// take split instead). None where the fused bounce fits.
    pub fn fused_past_budget(&self, spheres: u32, lights: u32) -> Option<(u64, u32)> {
        let budget = self.loop_budget?;
        let batch = match self.layout {
            Layout::Naive | Layout::Bvh => 0,
            Layout::Incremental | Layout::Hybrid => self.shared_capacity.min(spheres).max(1),
        };
        let iterations = loops::fused_iterations(self.layout, batch, spheres, lights);
        (iterations > budget as u64).then_some((iterations, budget))
    }

    /// The fused pipeline's bounce (bounce_fused.wgsl, or bounce_fused_bvh.wgsl): the
    /// closest hit, the shadow rays, the texel into `layer` and the next ray of the
    /// active work in one dispatch, writing what intersect, shadows, lighting and reflect
    /// write of the layer and the rays.
    pub fn fused_bounce(&mut self, f: &Frame, layer: &Layer) -> Result<(), WgpuError> {
        if let Some(budget) = self.loop_budget {
            let p = &f.params;
            let iterations =
                loops::fused_iterations(self.layout, p.shared_spheres, p.num_spheres, p.num_lights);
            if iterations > budget as u64 {
                return Err(WgpuError::PipelineLoopBudget {
                    pipeline: "fused",
                    iterations,
                    budget,
                });
            }
        }
        let (stage, entry) = fused_stage(self.layout, self.gpu.subgroups);
        let listed = f.active.is_some();
        let slot = match listed {
            false => &mut self.pipelines.fused[f.specular as usize],
            true => {
                let p = self.listed.as_mut().expect("open_lists made the pipelines");
                &mut p.fused[f.specular as usize]
            }
        };
        if slot.is_none() {
            let constants: &[(&str, f64)] = match f.specular {
                true => &[],
                false => &[("SPECULAR", 0.0)],
            };
            *slot = Some(make_pipeline(
                &self.gpu,
                self.shared_capacity,
                listed,
                stage,
                entry,
                constants,
                self.precision,
            )?);
        }
        let pipeline = slot.clone().expect("made above");
        let cell = match listed {
            false => &layer.fused,
            true => &layer.fused_listed,
        };
        let group = cell.get_or_init(|| {
            bind(&self.gpu, &pipeline, stage, |b| match b {
                Buf::Layer => Some(layer.texels.as_entire_binding()),
                b => f.sources.get(b),
            })
        });
        let label = Stage::BounceFused.name();
        let Some(k) = f.active else {
            let pixels = f.params.tile_pixels();
            return self.pass(label, &pipeline, &[group], Size::Direct(pixels));
        };
        let list = &f.lists[k];
        let work = list.fused.get_or_init(|| {
            self.gpu
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("work list"),
                    layout: &pipeline.get_bind_group_layout(1),
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: list.entries.as_entire_binding(),
                    }],
                })
        });
        self.pass(label, &pipeline, &[group, work], Size::Indirect(&list.args))
    }

    pub fn clear(&mut self, _f: &Frame, image: &Layer) -> Result<(), WgpuError> {
        self.encoder().clear_buffer(&image.texels, 0, None);
        Ok(())
    }

    /// A stage over the image alone (`Stage::texel`: `params` and the image, rewritten in
    /// place) over every tile pixel, its pipeline made on the first dispatch.
    pub fn texel_stage(&mut self, f: &Frame, stage: Stage, image: &Layer) -> Result<(), WgpuError> {
        let module = self.pipeline_on_use(stage)?;
        // One bind group a tile: cheap beside the dispatch, and nothing to keep in step
        // with the layer.
        let group = bind(&self.gpu, self.pipelines.get(stage), module, |b| match b {
            Buf::Image => Some(image.texels.as_entire_binding()),
            b => f.sources.get(b),
        });
        self.dispatch(stage, &group, f.params.tile_pixels())
    }

    /// Makes `stage`'s pipeline (from its file, entry point its name) where it has none
    /// yet, and returns its module: the stages that need no field of [`Pipelines`].
    pub(crate) fn pipeline_on_use(&mut self, stage: Stage) -> Result<Module, WgpuError> {
        let module = Module::of(stage, self.layout);
        if !self.pipelines.on_use.contains_key(&stage) {
            let pipeline = Pipelines::make(
                &self.gpu,
                module,
                stage.name(),
                self.shared_capacity,
                self.precision,
                &[],
            )?;
            self.pipelines.on_use.insert(stage, pipeline);
        }
        Ok(module)
    }

    /// Records one launch of `stage`: ceil(pixels / WORKGROUP_SIZE) workgroups, timed
    /// under the stage's name.
    pub(crate) fn dispatch(
        &mut self,
        stage: Stage,
        group: &wgpu::BindGroup,
        pixels: u32,
    ) -> Result<(), WgpuError> {
        self.dispatch_spec(stage, true, group, pixels)
    }

    /// [`Engine::dispatch`] of the stage's pipeline specialised for `specular`.
    pub(crate) fn dispatch_spec(
        &mut self,
        stage: Stage,
        specular: bool,
        group: &wgpu::BindGroup,
        pixels: u32,
    ) -> Result<(), WgpuError> {
        let p = &self.pipelines;
        let pipeline = match stage {
            Stage::Lighting => p.lighting_for(specular),
            _ => p.get(stage),
        }
        .clone();
        self.pass(stage.name(), &pipeline, &[group], Size::Direct(pixels))
    }
}
