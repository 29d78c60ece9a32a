//! The WGSL sources, one file per stage of the registry (named as the stage), each built
//! into its own module behind the shared declarations. A module's bindings are the
//! registry's arguments of its stage in order ([`Module::args`]; checked against every
//! file by tests/stage_table.rs).

/// Threads per workgroup: WG_SIZE in types.wgsl.
pub const WORKGROUP_SIZE: u32 = 64;

/// The struct declarations every stage shares (checked against kernels-ptx by a test).
pub const TYPES: &str = include_str!("../shaders/types.wgsl");
/// Helpers more than one stage needs (kernels-ptx's math.rs and cross-stage functions).
pub const MATH: &str = include_str!("../shaders/math.wgsl");

/// The sphere test in f32 (`Params::test_precision` PRECISION_F32).
pub const SPHERE_F32: &str = include_str!("../shaders/sphere.wgsl");
/// The same functions with the test's arithmetic in f64 (PRECISION_F64; the adapter
/// needs SHADER_F64).
pub const SPHERE_F64: &str = include_str!("../shaders/sphere_f64.wgsl");

use strata_kernels::registry::{Arg, Buf, Layout, On, Stage, Walk};

/// A WGSL module: the file of a stage of the registry, or the bvh layout's own file of a
/// stage that walks the hierarchy ([`Stage::walks`]: NAME_bvh.wgsl, its own bindings).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Module {
    pub stage: Stage,
    pub bvh: bool,
}

/// The bvh layout's walks, prepended to the modules of its stages only.
pub const BVH: &str = include_str!("../shaders/bvh.wgsl");
/// One bounce of one pixel (closest hit, shadow rays, the texel, the next ray), prepended
/// to the fused stages' and the megakernel's modules only.
pub const BOUNCE: &str = include_str!("../shaders/bounce.wgsl");
/// The tree's split of a hit, prepended to the tree's split and spawn modules only.
pub const TREE: &str = include_str!("../shaders/tree.wgsl");
/// The fused bounce culled per subgroup (its entry `bounce_fused_packet`), prepended to
/// the fused stage's module where the adapter has subgroups (naga takes the subgroup
/// builtins behind the device's SUBGROUP feature, with no `enable` directive).
pub const PACKET: &str = include_str!("../shaders/packet.wgsl");

/// compact.wgsl's second entry, `list_dispatch` (a work list's indirect dispatch
/// arguments from its count): its bindings, after compact's.
pub const LIST_DISPATCH: [Arg; 2] = [
    Arg {
        buf: Buf::List,
        write: false,
        on: On::Wgpu,
    },
    Arg {
        buf: Buf::DispatchArgs,
        write: true,
        on: On::Wgpu,
    },
];

impl Module {
    /// Every module: each stage's file, and the bvh layout's own.
    pub fn all() -> impl Iterator<Item = Module> {
        Stage::ALL.into_iter().flat_map(|stage| {
            let bvh = stage.walks().then_some(Module { stage, bvh: true });
            [Some(Module { stage, bvh: false }), bvh]
                .into_iter()
                .flatten()
        })
    }

    /// The module of `stage` on `layout`: the bvh layout's own where the stage has one.
    pub const fn of(stage: Stage, layout: Layout) -> Module {
        Module {
            stage,
            bvh: layout.hierarchy() && stage.walks(),
        }
    }

    /// The file's name (without .wgsl): the stage's name, with `_bvh` for the bvh
    /// layout's own.
    pub fn name(self) -> &'static str {
        match (self.stage, self.bvh) {
            (Stage::Intersect, true) => "intersect_bvh",
            (Stage::Shadows, true) => "shadows_bvh",
            (Stage::BounceFused, true) => "bounce_fused_bvh",
            (s, _) => s.name(),
        }
    }

    /// Group 0's bindings 0, 1, ...: the registry's arguments that wgpu passes
    /// ([`Stage::args`]; the bvh layout's modules walk with a stack).
    pub fn args(self) -> impl Iterator<Item = Arg> {
        let walk = self.bvh.then_some(Walk::Stack);
        self.stage.args(walk).iter().copied().filter(|a| a.wgpu())
    }

    /// The stage's own file, shaders/NAME.wgsl for the module's [`Module::name`] (every
    /// module has one: `modules_map_from_the_registry`).
    pub fn source(self) -> &'static str {
        wgsl_file(self.name())
            .unwrap_or_else(|| panic!("no wgpu-fallback/shaders/{}.wgsl", self.name()))
    }
}

// `wgsl_file(name)`: every shaders/*.wgsl, embedded by build.rs.
include!(concat!(env!("OUT_DIR"), "/wgsl_files.rs"));

/// `pixel_index` of a module over every tile pixel: the thread's own index.
const EVERY_PIXEL: &str = "
const LISTED_WORK: bool = false;
fn pixel_index(wg: vec3<u32>, groups: vec3<u32>, lid: u32) -> u32 {
    return thread_index(wg, groups, lid);
}
";

/// `pixel_index` of a module over a work list (`--compact on`, group 1): the thread's
/// entry of the list (count at word 0), or a pixel past every tile (which each stage's
/// `i >= tile pixels` check leaves out) for threads past the count.
const LISTED: &str = "
@group(1) @binding(0) var<storage, read> work: array<u32>;
const LISTED_WORK: bool = true;
fn pixel_index(wg: vec3<u32>, groups: vec3<u32>, lid: u32) -> u32 {
    let j = thread_index(wg, groups, lid);
    if j >= work[0] {
        return 0xffffffffu;
    }
    return work[j + 1u];
}
";

/// The complete module of `stage`: the workgroup array's capacity (a const, since WGSL
/// sizes workgroup arrays at shader creation), types.wgsl, math.wgsl, the sphere test of
/// `precision` (`Params::test_precision`: the one place it is switched on), the thread's
/// pixel, the bvh walks and the bounce body where the stage uses them, the stage.
pub fn module_source(stage: Module, shared_capacity: u32, precision: u32) -> String {
    module_source_for(stage, shared_capacity, false, precision, false)
}

/// [`module_source`], its stage over the work list bound at group 1 when `listed`, and
/// the fused stage's module with packet.wgsl when `subgroups` (the adapter has them).
pub fn module_source_for(
    stage: Module,
    shared_capacity: u32,
    listed: bool,
    precision: u32,
    subgroups: bool,
) -> String {
    let work = if listed { LISTED } else { EVERY_PIXEL };
    let bvh = if stage.bvh { BVH } else { "" };
    let bounce = match stage.stage {
        Stage::Mega | Stage::BounceFused => BOUNCE,
        Stage::TreeSplit | Stage::TreeSpawn => TREE,
        _ => "",
    };
    let sphere = if precision == strata_kernels::PRECISION_F64 {
        SPHERE_F64
    } else {
        SPHERE_F32
    };
    let packet = match subgroups && stage == Module::of(Stage::BounceFused, Layout::Naive) {
        true => PACKET,
        false => "",
    };
    format!(
        "const SHARED_CAPACITY: u32 = {shared_capacity}u;\nconst TREE_CHUNK: u32 = {}u;\n{TYPES}\n{MATH}\n{sphere}\n{work}\n{bvh}\n{bounce}\n{packet}\n{}",
        strata_kernels::tree::TREE_CHUNK,
        stage.source()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every stage has its file on every layout, the bvh layout's own where it walks the
    /// hierarchy, named for the stage.
    #[test]
    fn modules_map_from_the_registry() {
        let all: Vec<_> = Module::all().collect();
        for stage in Stage::ALL {
            for layout in Layout::ALL {
                let m = Module::of(stage, layout);
                assert!(all.contains(&m), "{m:?}");
                assert_eq!(m.bvh, layout.hierarchy() && stage.walks());
            }
        }
        for m in all {
            let file = match m.bvh {
                true => format!("{}_bvh", m.stage.name()),
                false => m.stage.name().to_string(),
            };
            assert_eq!(m.name(), file, "{m:?}");
            assert!(wgsl_file(m.name()).is_some(), "shaders/{file}.wgsl");
        }
    }
}
