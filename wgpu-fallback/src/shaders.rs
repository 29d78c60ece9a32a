//! The WGSL sources, one file per stage (named as in kernels-ptx/src/stages), each built
//! into its own module behind the shared declarations.

/// The struct declarations every stage shares (checked against kernels-ptx by a test).
pub const TYPES: &str = include_str!("../shaders/types.wgsl");
/// Helpers more than one stage needs (kernels-ptx's math.rs and cross-stage functions).
pub const MATH: &str = include_str!("../shaders/math.wgsl");

/// The sphere test in f32 (`Params::test_precision` PRECISION_F32).
pub const SPHERE_F32: &str = include_str!("../shaders/sphere.wgsl");
/// The same functions with the test's arithmetic in f64 (PRECISION_F64; the adapter
/// needs SHADER_F64).
pub const SPHERE_F64: &str = include_str!("../shaders/sphere_f64.wgsl");

use strata_kernels::registry::{self, Layout};

/// A WGSL module: the file of a stage of the registry (`registry::Stage`, [`Stage::of`]),
/// one per stage, and the bvh layout's own intersect and shadows (their own bindings).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Camera,
    Intersect,
    Shadows,
    Lighting,
    Reflect,
    Lerp,
    /// Forward accumulation (`--accumulate forward`).
    Accumulate,
    /// The megakernel (`--pipeline mega`): a whole frame per invocation.
    Mega,
    /// The 8-bit image, packed on the device for the read-back.
    Quantize,
    /// The bvh layout's intersect and shadows (their own bindings: the hierarchy).
    IntersectBvh,
    ShadowsBvh,
    /// `--compact on`: the live rays into the next bounce's work list, and the indirect
    /// dispatch of a list.
    Compact,
    /// The fused pipeline (`--pipeline fused`): a whole bounce per dispatch, one entry
    /// point per sphere layout of the list.
    BounceFused,
    /// The same through the bvh layout's hierarchy.
    BounceFusedBvh,
}

/// The bvh layout's walks, prepended to the modules of its stages only.
pub const BVH: &str = include_str!("../shaders/bvh.wgsl");
/// One bounce of one pixel (closest hit, shadow rays, the texel, the next ray), prepended
/// to the fused stages' and the megakernel's modules only.
pub const BOUNCE: &str = include_str!("../shaders/bounce.wgsl");
/// The fused bounce culled per subgroup (its entry `bounce_fused_packet`), prepended to
/// the fused stage's module where the adapter has subgroups (naga takes the subgroup
/// builtins behind the device's SUBGROUP feature, with no `enable` directive).
pub const PACKET: &str = include_str!("../shaders/packet.wgsl");

impl Stage {
    pub const ALL: [Stage; 14] = [
        Stage::Camera,
        Stage::Intersect,
        Stage::Shadows,
        Stage::Lighting,
        Stage::Reflect,
        Stage::Lerp,
        Stage::Accumulate,
        Stage::Mega,
        Stage::Quantize,
        Stage::IntersectBvh,
        Stage::ShadowsBvh,
        Stage::Compact,
        Stage::BounceFused,
        Stage::BounceFusedBvh,
    ];

    /// The registry's stage this module runs.
    pub const fn stage(self) -> registry::Stage {
        match self {
            Stage::Camera => registry::Stage::Camera,
            Stage::Intersect | Stage::IntersectBvh => registry::Stage::Intersect,
            Stage::Shadows | Stage::ShadowsBvh => registry::Stage::Shadows,
            Stage::Lighting => registry::Stage::Lighting,
            Stage::Reflect => registry::Stage::Reflect,
            Stage::Lerp => registry::Stage::Lerp,
            Stage::Accumulate => registry::Stage::Accumulate,
            Stage::Mega => registry::Stage::Mega,
            Stage::Quantize => registry::Stage::Quantize,
            Stage::Compact => registry::Stage::Compact,
            Stage::BounceFused | Stage::BounceFusedBvh => registry::Stage::FusedBounce,
        }
    }

    /// Whether this is the bvh layout's module of its stage.
    pub const fn bvh(self) -> bool {
        matches!(
            self,
            Stage::IntersectBvh | Stage::ShadowsBvh | Stage::BounceFusedBvh
        )
    }

    /// The module of the registry's `stage` on `layout` (the bvh layout's own where it
    /// has one); None for a stage with no WGSL file.
    pub fn of(stage: registry::Stage, layout: Layout) -> Option<Stage> {
        Stage::ALL
            .into_iter()
            .find(|m| m.stage() == stage && (m.bvh() == layout.hierarchy() || !m.has_bvh_twin()))
    }

    /// Whether the bvh layout has its own module of this one's stage.
    fn has_bvh_twin(self) -> bool {
        Stage::ALL
            .into_iter()
            .any(|m| m.bvh() && m.stage() == self.stage())
    }

    /// The file's name (without .wgsl): the stage's name, with `_bvh` for the bvh
    /// layout's own modules.
    pub fn name(self) -> &'static str {
        match self {
            Stage::IntersectBvh => "intersect_bvh",
            Stage::ShadowsBvh => "shadows_bvh",
            Stage::BounceFusedBvh => "bounce_fused_bvh",
            s => s.stage().name(),
        }
    }

    /// The stage's own file.
    pub fn source(self) -> &'static str {
        match self {
            Stage::Camera => include_str!("../shaders/camera.wgsl"),
            Stage::Intersect => include_str!("../shaders/intersect.wgsl"),
            Stage::Shadows => include_str!("../shaders/shadows.wgsl"),
            Stage::Lighting => include_str!("../shaders/lighting.wgsl"),
            Stage::Reflect => include_str!("../shaders/reflect.wgsl"),
            Stage::Lerp => include_str!("../shaders/lerp.wgsl"),
            Stage::Accumulate => include_str!("../shaders/accumulate.wgsl"),
            Stage::Mega => include_str!("../shaders/mega.wgsl"),
            Stage::Quantize => include_str!("../shaders/quantize.wgsl"),
            Stage::IntersectBvh => include_str!("../shaders/intersect_bvh.wgsl"),
            Stage::ShadowsBvh => include_str!("../shaders/shadows_bvh.wgsl"),
            Stage::Compact => include_str!("../shaders/compact.wgsl"),
            Stage::BounceFused => include_str!("../shaders/bounce_fused.wgsl"),
            Stage::BounceFusedBvh => include_str!("../shaders/bounce_fused_bvh.wgsl"),
        }
    }
}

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
pub fn module_source(stage: Stage, shared_capacity: u32, precision: u32) -> String {
    module_source_for(stage, shared_capacity, false, precision, false)
}

/// [`module_source`], its stage over the work list bound at group 1 when `listed`, and
/// the fused stage's module with packet.wgsl when `subgroups` (the adapter has them).
pub fn module_source_for(
    stage: Stage,
    shared_capacity: u32,
    listed: bool,
    precision: u32,
    subgroups: bool,
) -> String {
    let work = if listed { LISTED } else { EVERY_PIXEL };
    let bvh = match stage {
        Stage::IntersectBvh | Stage::ShadowsBvh | Stage::BounceFusedBvh => BVH,
        _ => "",
    };
    let bounce = match stage {
        Stage::Mega | Stage::BounceFused | Stage::BounceFusedBvh => BOUNCE,
        _ => "",
    };
    let sphere = if precision == strata_kernels::PRECISION_F64 {
        SPHERE_F64
    } else {
        SPHERE_F32
    };
    let packet = match subgroups && stage == Stage::BounceFused {
        true => PACKET,
        false => "",
    };
    format!(
        "const SHARED_CAPACITY: u32 = {shared_capacity}u;\n{TYPES}\n{MATH}\n{sphere}\n{work}\n{bvh}\n{bounce}\n{packet}\n{}",
        stage.source()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every module serves one stage of the registry on the layouts it maps from, and
    /// every stage with a WGSL file is found on every layout.
    #[test]
    fn modules_map_from_the_registry() {
        for m in Stage::ALL {
            let layouts: Vec<_> = Layout::ALL
                .into_iter()
                .filter(|&l| Stage::of(m.stage(), l) == Some(m))
                .collect();
            assert!(!layouts.is_empty(), "{m:?} is no stage's module");
            assert!(layouts
                .iter()
                .all(|l| l.hierarchy() == m.bvh() || !m.has_bvh_twin()));
        }
        for stage in registry::Stage::ALL {
            let found: Vec<_> = Layout::ALL.map(|l| Stage::of(stage, l)).into();
            assert!(
                found.iter().all(Option::is_some) || found.iter().all(Option::is_none),
                "{stage:?}: {found:?}"
            );
        }
        assert_eq!(
            Stage::of(registry::Stage::Intersect, Layout::Bvh),
            Some(Stage::IntersectBvh)
        );
        assert_eq!(
            Stage::of(registry::Stage::Shadows, Layout::Hybrid),
            Some(Stage::Shadows)
        );
        assert_eq!(
            Stage::of(registry::Stage::FusedBounce, Layout::Bvh),
            Some(Stage::BounceFusedBvh)
        );
        for m in Stage::ALL {
            let file = match m.bvh() {
                true => format!("{}_bvh", m.stage().name()),
                false => m.stage().name().to_string(),
            };
            assert_eq!(m.name(), file, "{m:?}");
        }
    }
}
