//! `--compact on` on the engine: the work lists of a frame, the compaction into them and
//! the stages dispatched over them (their listed pipelines, indirectly).

use strata_kernels::registry::{Buf, Stage};

use crate::engine::{Engine, Size};
use crate::error::WgpuError;
use crate::frame::{Frame, WorkList};
use crate::pipelines::{bind, bind_at, list_dispatch_bindings, Listed};
use crate::shaders::Module;

impl Engine {
    /// Allocates `count` work lists for the frame's tile size (`--compact on`), making
    /// the listed pipelines on first use.
    pub fn open_lists(&mut self, f: &mut Frame, count: usize) -> Result<(), WgpuError> {
        if self.listed.is_none() {
            self.listed = Some(Box::new(Listed::new(
                &self.gpu,
                self.layout,
                self.shared_capacity,
                self.precision,
            )?));
        }
        let (g, p) = (&self.gpu, self.listed.as_ref().expect("made above"));
        use wgpu::BufferUsages as U;
        let groups = self.groups_of([&p.intersect, &p.shadows, &p.reflect]);
        f.listed_groups = Some(Box::new(f.sources.groups(g, groups)));
        let compact = Module::of(Stage::Compact, self.layout);
        f.lists.clear();
        for _ in 0..count {
            let entries = g.buffer("work list", (f.capacity + 1) * 4, U::STORAGE | U::COPY_DST)?;
            let args = g.buffer(
                "work list dispatch",
                12,
                U::STORAGE | U::INDIRECT | U::COPY_DST,
            )?;
            let work = |pipeline: &wgpu::ComputePipeline| {
                g.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("work list"),
                    layout: &pipeline.get_bind_group_layout(1),
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: entries.as_entire_binding(),
                    }],
                })
            };
            let into = |pipeline: &wgpu::ComputePipeline| {
                bind(g, pipeline, compact, |b| match b {
                    Buf::Next => Some(entries.as_entire_binding()),
                    b => f.sources.get(b),
                })
            };
            let dispatch = bind_at(
                g,
                &p.list_dispatch,
                "list_dispatch",
                list_dispatch_bindings(compact),
                |b| match b {
                    Buf::List => Some(entries.as_entire_binding()),
                    Buf::DispatchArgs => Some(args.as_entire_binding()),
                    _ => None,
                },
            );
            f.lists.push(WorkList {
                work: [
                    work(&p.intersect),
                    work(&p.shadows),
                    work(p.lighting_for(f.specular)),
                    work(&p.reflect),
                    work(&p.lerp),
                    work(&p.compact),
                ],
                into: [into(&p.compact_all), into(&p.compact)],
                dispatch,
                fused: Default::default(),
                entries,
                args,
            });
        }
        g.check("allocating the work lists")
    }

    /// The stages recorded from now on run over work list `list`, or every tile pixel.
    pub fn use_list(&mut self, f: &mut Frame, list: Option<usize>) -> Result<(), WgpuError> {
        assert!(
            list.is_none_or(|k| k < f.lists.len()),
            "no work list {list:?}"
        );
        f.active = list;
        Ok(())
    }

    /// Work list `list` = the pixels of the active work whose ray is alive, and its
    /// indirect dispatch, all on the device.
    pub fn compact(&mut self, f: &Frame, list: usize) -> Result<(), WgpuError> {
        let next = &f.lists[list];
        self.encoder().clear_buffer(&next.entries, 0, Some(4));
        let p = self.listed.as_ref().expect("open_lists made the pipelines");
        let (compact_all, compact, list_dispatch) = (
            p.compact_all.clone(),
            p.compact.clone(),
            p.list_dispatch.clone(),
        );
        let label = Stage::Compact.name();
        match f.active {
            None => self.pass(
                label,
                &compact_all,
                &[&next.into[0]],
                Size::Direct(f.params.tile_pixels()),
            )?,
            Some(k) => {
                let from = &f.lists[k];
                self.pass(
                    label,
                    &compact,
                    &[&next.into[1], &from.work[5]],
                    Size::Indirect(&from.args),
                )?
            }
        }
        self.pass(label, &list_dispatch, &[&next.dispatch], Size::Direct(1))
    }

    /// Records `stage` with `group` over the frame's active work: every tile pixel, or
    /// the active list (its listed pipeline, the list at group 1, dispatched indirectly).
    pub(crate) fn dispatch_work(
        &mut self,
        f: &Frame,
        stage: Stage,
        group: &wgpu::BindGroup,
    ) -> Result<(), WgpuError> {
        let Some(k) = f.active else {
            return self.dispatch_spec(stage, f.specular, group, f.params.tile_pixels());
        };
        let list = &f.lists[k];
        let p = self.listed.as_ref().expect("open_lists made the pipelines");
        let (pipeline, slot) = match stage {
            Stage::Intersect => (&p.intersect, 0),
            Stage::Shadows => (&p.shadows, 1),
            Stage::Lighting => (p.lighting_for(f.specular), 2),
            Stage::Reflect => (&p.reflect, 3),
            Stage::Lerp => (&p.lerp, 4),
            // The fused bounce and compaction have their own dispatches; the others have
            // no work-list form (`Stage::listed`).
            _ => unreachable!("{} is not dispatched here", stage.name()),
        };
        let pipeline = pipeline.clone();
        self.pass(
            stage.name(),
            &pipeline,
            &[group, &list.work[slot]],
            Size::Indirect(&list.args),
        )
    }
}
