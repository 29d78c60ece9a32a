//! The registry every backend reads: the sphere layouts, the stages of a frame and the
//! CUDA kernels, each named once.
//!
//! A new stage is a [`Stage`] variant (its name and facts below), its rows in [`KERNELS`]
//! (one per PTX entry of kernels-ptx/src/entry.rs), its WGSL file in
//! wgpu-fallback/src/shaders.rs, and one `Backend` method per backend. The CUDA backend
//! finds every kernel through [`kernel`], so a launch names a stage and the variant it
//! needs, never a string; a test checks the table against the shipped PTX both ways.
//!
//! Host only: the PTX build has no use for it (and must not grow from it).

/// How the intersect stage holds the sphere list: the paper's three layouts, and the bvh
/// layout (a hierarchy built on the host, the paper's future work).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Layout {
    #[default]
    Naive,
    Incremental,
    Hybrid,
    Bvh,
}

/// How a layout's intersect kernel uses workgroup (shared) memory, which sets
/// `Params::shared_spheres`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SharedSpheres {
    /// Every sphere read from global memory.
    None,
    /// All spheres staged through shared memory in fixed-size batches.
    Batches,
    /// A prefix held in shared memory, the rest read from global memory.
    Prefix,
}

impl Layout {
    /// Every layout, the paper's three first.
    pub const ALL: [Layout; 4] = [
        Layout::Naive,
        Layout::Incremental,
        Layout::Hybrid,
        Layout::Bvh,
    ];
    /// The paper's three.
    pub const PAPER: [Layout; 3] = [Layout::Naive, Layout::Incremental, Layout::Hybrid];

    /// The name on the command line, in kernel names and in bench configurations.
    pub const fn name(self) -> &'static str {
        match self {
            Layout::Naive => "naive",
            Layout::Incremental => "incremental",
            Layout::Hybrid => "hybrid",
            Layout::Bvh => "bvh",
        }
    }

    /// What the layout does, in a line (`--layout`'s help).
    pub const fn about(self) -> &'static str {
        match self {
            Layout::Naive => "Every thread reads the sphere list from global memory",
            Layout::Incremental => "Spheres staged through shared memory in fixed-size batches",
            Layout::Hybrid => {
                "A prefix of the spheres held in shared memory, the rest read from global memory"
            }
            Layout::Bvh => {
                "A bounding volume hierarchy built on the host: each ray tests only the \
                 spheres whose boxes it enters (the paper's future work)"
            }
        }
    }

    /// The layout named `name`, if any.
    pub fn from_name(name: &str) -> Option<Layout> {
        Layout::ALL.into_iter().find(|l| l.name() == name)
    }

    pub const fn shared_spheres(self) -> SharedSpheres {
        match self {
            Layout::Naive | Layout::Bvh => SharedSpheres::None,
            Layout::Incremental => SharedSpheres::Batches,
            Layout::Hybrid => SharedSpheres::Prefix,
        }
    }

    /// Whether intersect and shadows walk the host's hierarchy (their own kernels and
    /// bindings) rather than the flat sphere list.
    pub const fn hierarchy(self) -> bool {
        matches!(self, Layout::Bvh)
    }

    /// One of the paper's three.
    pub const fn is_paper(self) -> bool {
        !self.hierarchy()
    }
}

/// How the bvh layout's intersect and shadows kernels walk the hierarchy
/// (kernels-ptx/src/stages/bvh.rs): with a per-thread stack, nearer child first (local
/// memory on the GPU), or stackless by each node's escape index (none).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Walk {
    #[default]
    Stack,
    Stackless,
}

impl Walk {
    pub const ALL: [Walk; 2] = [Walk::Stack, Walk::Stackless];

    /// The name in STRATA_CUDA_BVH_WALK and in kernel names (`_stackless`).
    pub const fn name(self) -> &'static str {
        match self {
            Walk::Stack => "stack",
            Walk::Stackless => "stackless",
        }
    }

    pub fn from_name(name: &str) -> Option<Walk> {
        Walk::ALL.into_iter().find(|w| w.name() == name)
    }
}

/// A stage of a frame: a kernel launch in every backend (a `Backend` method, a PTX
/// entry, a WGSL file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    Camera,
    Intersect,
    Shadows,
    Lighting,
    Reflect,
    Lerp,
    /// Forward accumulation (`--accumulate forward`).
    Accumulate,
    /// Intersect, shadows, lighting and reflect in one kernel (`--pipeline fused`).
    FusedBounce,
    /// A whole frame per pixel, composited forward (`--pipeline mega`).
    Mega,
    /// The 8-bit image, packed on the device for the read-back.
    Quantize,
    /// `--compact on`: the live rays into the next bounce's work list.
    Compact,
}

impl Stage {
    pub const ALL: [Stage; 11] = [
        Stage::Camera,
        Stage::Intersect,
        Stage::Shadows,
        Stage::Lighting,
        Stage::Reflect,
        Stage::Lerp,
        Stage::Accumulate,
        Stage::FusedBounce,
        Stage::Mega,
        Stage::Quantize,
        Stage::Compact,
    ];

    /// The stage's name: the first word of its kernels' names and of its WGSL file.
    pub const fn name(self) -> &'static str {
        match self {
            Stage::Camera => "camera",
            Stage::Intersect => "intersect",
            Stage::Shadows => "shadows",
            Stage::Lighting => "lighting",
            Stage::Reflect => "reflect",
            Stage::Lerp => "lerp",
            Stage::Accumulate => "accumulate",
            Stage::FusedBounce => "bounce_fused",
            Stage::Mega => "mega",
            Stage::Quantize => "quantize",
            Stage::Compact => "compact",
        }
    }

    /// The stage's name in per-stage timings (`strata bench`, `render --timings`).
    pub const fn label(self) -> &'static str {
        match self {
            Stage::FusedBounce => "fused bounce",
            s => s.name(),
        }
    }

    /// Whether the stage has kernels over a work list (`--compact on`: a listed row of
    /// [`KERNELS`]); the others always run over every tile pixel.
    pub const fn listed(self) -> bool {
        let mut i = 0;
        while i < KERNELS.len() {
            if KERNELS[i].stage as u8 == self as u8 && KERNELS[i].listed {
                return true;
            }
            i += 1;
        }
        false
    }
}

/// What picks one kernel of a stage, beside the stage itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    pub layout: Layout,
    /// Over the active work list (`*_listed`), or over every tile pixel.
    pub listed: bool,
    /// With the highlight term; false takes the plan's specialised kernel (`*_nospec`)
    /// where the stage has one.
    pub specular: bool,
    /// The hierarchy's walk, for the kernels that walk it (the others serve both).
    pub walk: Walk,
}

impl Variant {
    /// Over every pixel, general kernels.
    pub const fn of(layout: Layout) -> Variant {
        Variant {
            layout,
            listed: false,
            specular: true,
            walk: Walk::Stack,
        }
    }
}

/// The layouts a kernel serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layouts {
    Every,
    Only(Layout),
}

impl Layouts {
    pub const fn has(self, layout: Layout) -> bool {
        match self {
            Layouts::Every => true,
            Layouts::Only(l) => l as u8 == layout as u8,
        }
    }
}

/// One PTX entry point of kernels-ptx/src/entry.rs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Kernel {
    pub name: &'static str,
    pub stage: Stage,
    pub layouts: Layouts,
    pub listed: bool,
    /// Some(false): the `*_nospec` specialisation (no highlight term); None: the stage
    /// has one kernel for both.
    pub specular: Option<bool>,
    /// The buffers the host passes (the work list included), checked against the PTX's
    /// parameter list when the module loads and before every launch.
    pub params: usize,
    /// Some: a kernel that walks the hierarchy this way; None: walks none.
    pub walk: Option<Walk>,
}

impl Kernel {
    pub const fn serves(&self, stage: Stage, v: Variant) -> bool {
        self.stage as u8 == stage as u8
            && self.layouts.has(v.layout)
            && self.listed == v.listed
            && match self.specular {
                None => true,
                Some(s) => s == v.specular,
            }
            && match self.walk {
                None => true,
                Some(w) => w as u8 == v.walk as u8,
            }
    }
}

const fn k(
    name: &'static str,
    stage: Stage,
    layouts: Layouts,
    listed: bool,
    specular: Option<bool>,
    params: usize,
) -> Kernel {
    Kernel {
        name,
        stage,
        layouts,
        listed,
        specular,
        params,
        walk: None,
    }
}

/// A bvh layout kernel of `stage` that walks the hierarchy by `walk`.
const fn w(name: &'static str, stage: Stage, walk: Walk, listed: bool, params: usize) -> Kernel {
    Kernel {
        walk: Some(walk),
        ..k(name, stage, Only(Layout::Bvh), listed, None, params)
    }
}

use Layouts::{Every, Only};

/// Every PTX entry point. The names follow one rule (tested): the stage's name, the
/// layout's for a kernel of one layout, `_stackless` for the hierarchy's stackless walk,
/// `_listed` over a work list, `_nospec` without the highlight term; compact over every
/// pixel is `compact_all`.
#[rustfmt::skip]
pub const KERNELS: [Kernel; 38] = [
    //  name                            stage               layouts                    listed specular     buffers
    k("camera",                         Stage::Camera,      Every,                     false, None,        2),
    k("intersect_naive",                Stage::Intersect,   Only(Layout::Naive),       false, None,        4),
    k("intersect_incremental",          Stage::Intersect,   Only(Layout::Incremental), false, None,        4),
    k("intersect_hybrid",               Stage::Intersect,   Only(Layout::Hybrid),      false, None,        4),
    w("intersect_bvh",                 Stage::Intersect,   Walk::Stack,               false, 8),
    w("intersect_bvh_stackless",       Stage::Intersect,   Walk::Stackless,           false, 9),
    k("shadows_naive",                  Stage::Shadows,     Only(Layout::Naive),       false, None,        5),
    k("shadows_incremental",            Stage::Shadows,     Only(Layout::Incremental), false, None,        5),
    k("shadows_hybrid",                 Stage::Shadows,     Only(Layout::Hybrid),      false, None,        5),
    w("shadows_bvh",                   Stage::Shadows,     Walk::Stack,               false, 8),
    w("shadows_bvh_stackless",         Stage::Shadows,     Walk::Stackless,           false, 9),
    k("lighting",                       Stage::Lighting,    Every,                     false, Some(true),  7),
    k("lighting_nospec",                Stage::Lighting,    Every,                     false, Some(false), 7),
    k("reflect",                        Stage::Reflect,     Every,                     false, None,        4),
    k("lerp",                           Stage::Lerp,        Every,                     false, None,        3),
    k("accumulate",                     Stage::Accumulate,  Every,                     false, None,        3),
    k("bounce_fused",                   Stage::FusedBounce, Every,                     false, Some(true),  5),
    k("bounce_fused_nospec",            Stage::FusedBounce, Every,                     false, Some(false), 5),
    k("mega",                           Stage::Mega,        Every,                     false, None,        5),
    k("quantize",                       Stage::Quantize,    Every,                     false, None,        3),
    k("compact_all",                    Stage::Compact,     Every,                     false, None,        3),
    k("compact_listed",                 Stage::Compact,     Every,                     true,  None,        4),
    k("intersect_naive_listed",         Stage::Intersect,   Only(Layout::Naive),       true,  None,        5),
    k("intersect_incremental_listed",   Stage::Intersect,   Only(Layout::Incremental), true,  None,        5),
    k("intersect_hybrid_listed",        Stage::Intersect,   Only(Layout::Hybrid),      true,  None,        5),
    w("intersect_bvh_listed",          Stage::Intersect,   Walk::Stack,               true,  9),
    w("intersect_bvh_stackless_listed",Stage::Intersect,   Walk::Stackless,           true,  10),
    k("shadows_naive_listed",           Stage::Shadows,     Only(Layout::Naive),       true,  None,        6),
    k("shadows_incremental_listed",     Stage::Shadows,     Only(Layout::Incremental), true,  None,        6),
    k("shadows_hybrid_listed",          Stage::Shadows,     Only(Layout::Hybrid),      true,  None,        6),
    w("shadows_bvh_listed",            Stage::Shadows,     Walk::Stack,               true,  9),
    w("shadows_bvh_stackless_listed",  Stage::Shadows,     Walk::Stackless,           true,  10),
    k("lighting_listed",                Stage::Lighting,    Every,                     true,  Some(true),  8),
    k("lighting_listed_nospec",         Stage::Lighting,    Every,                     true,  Some(false), 8),
    k("reflect_listed",                 Stage::Reflect,     Every,                     true,  None,        5),
    k("lerp_listed",                    Stage::Lerp,        Every,                     true,  None,        4),
    k("bounce_fused_listed",            Stage::FusedBounce, Every,                     true,  Some(true),  6),
    k("bounce_fused_listed_nospec",     Stage::FusedBounce, Every,                     true,  Some(false), 6),
];

/// The index in [`KERNELS`] of `stage`'s kernel for `v`, if it has one: a stage without
/// work-list kernels ([`Stage::listed`]) is looked up over every pixel.
pub fn kernel_index(stage: Stage, v: Variant) -> Option<usize> {
    let v = Variant {
        listed: v.listed && stage.listed(),
        ..v
    };
    KERNELS.iter().position(|k| k.serves(stage, v))
}

/// `stage`'s kernel for `v` ([`kernel_index`]).
pub fn kernel(stage: Stage, v: Variant) -> Option<&'static Kernel> {
    kernel_index(stage, v).map(|i| &KERNELS[i])
}

/// The kernel named `name`.
pub fn kernel_named(name: &str) -> Option<&'static Kernel> {
    KERNELS.iter().find(|k| k.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;
    use std::format;
    use std::string::String;
    use std::vec::Vec;

    /// kernels-ptx/src/entry.rs compiled, without and with the any-sphere-test feature
    /// (ci/build-ptx.sh keeps both current): the same entry points.
    const MODULES: [&str; 2] = [
        include_str!("../ptx/strata_kernels.ptx"),
        include_str!("../ptx/strata_kernels_any_test.ptx"),
    ];

    /// The `.entry NAME(` of a shipped module, with their parameter counts.
    fn ptx_entries(ptx: &str) -> Vec<(String, usize)> {
        let mut out = Vec::new();
        let mut rest = ptx;
        while let Some(at) = rest.find(".entry ") {
            let after = &rest[at + ".entry ".len()..];
            let open = after.find('(').expect("an entry's parameter list");
            let close = after.find(')').expect("an entry's parameter list ends");
            out.push((
                after[..open].trim().into(),
                after[open..close].matches(".param").count(),
            ));
            rest = &after[close..];
        }
        out
    }

    /// Every kernel the registry names is in both modules with the parameters the host
    /// passes, and every PTX entry is in the registry.
    #[test]
    fn the_registry_is_the_shipped_ptx() {
        for ptx in MODULES {
            let entries = ptx_entries(ptx);
            assert!(!entries.is_empty());
            for k in KERNELS {
                let found = entries.iter().find(|(n, _)| n == k.name);
                assert_eq!(found.map(|e| e.1), Some(k.params), "kernel {}", k.name);
            }
            for (name, _) in &entries {
                assert!(
                    kernel_named(name).is_some(),
                    "PTX entry {name} is not in KERNELS"
                );
            }
        }
        let names: BTreeSet<_> = KERNELS.iter().map(|k| k.name).collect();
        assert_eq!(names.len(), KERNELS.len(), "a kernel named twice");
    }

    /// The name of a kernel is made of its place in the table.
    #[test]
    fn kernel_names_follow_the_rule() {
        for k in KERNELS {
            let mut want = String::from(k.stage.name());
            if let Layouts::Only(l) = k.layouts {
                want += "_";
                want += l.name();
            }
            if k.walk == Some(Walk::Stackless) {
                want += "_stackless";
            }
            match (k.stage, k.listed) {
                (Stage::Compact, false) => want += "_all",
                (_, true) => want += "_listed",
                _ => {}
            }
            if k.specular == Some(false) {
                want += "_nospec";
            }
            assert_eq!(k.name, want);
        }
    }

    /// Each stage has exactly one kernel for each variant a launch can ask for (a stage
    /// without work-list kernels answers a listed launch with its own).
    #[test]
    fn every_variant_has_one_kernel() {
        for stage in Stage::ALL {
            for layout in Layout::ALL {
                for listed in [false, true] {
                    for specular in [false, true] {
                        for walk in Walk::ALL {
                            let v = Variant {
                                layout,
                                listed,
                                specular,
                                walk,
                            };
                            let want = Variant {
                                listed: listed && stage.listed(),
                                ..v
                            };
                            let serving: Vec<_> =
                                KERNELS.iter().filter(|k| k.serves(stage, want)).collect();
                            assert_eq!(serving.len(), 1, "{stage:?} {v:?}: {serving:?}");
                            assert_eq!(kernel(stage, v), Some(serving[0]));
                        }
                    }
                }
            }
        }
        assert_eq!(
            kernel(Stage::Intersect, Variant::of(Layout::Hybrid)).map(|k| k.name),
            Some("intersect_hybrid")
        );
        let f = format!("{:?}", kernel(Stage::Shadows, Variant::of(Layout::Bvh)));
        assert!(f.contains("shadows_bvh"), "{f}");
        // The paper's layouts hold the shadow stage's spheres as intersect's.
        for l in Layout::PAPER {
            for listed in [false, true] {
                let v = Variant {
                    listed,
                    ..Variant::of(l)
                };
                let want = format!(
                    "shadows_{}{}",
                    l.name(),
                    if listed { "_listed" } else { "" }
                );
                assert_eq!(kernel(Stage::Shadows, v).map(|k| k.name), Some(&*want));
            }
        }
    }

    /// The stages a work list never reaches: the camera makes every ray, and the forward,
    /// megakernel and 8-bit passes run over every pixel.
    #[test]
    fn listed_stages_are_the_bounce_stages() {
        let unlisted: Vec<_> = Stage::ALL.into_iter().filter(|s| !s.listed()).collect();
        assert_eq!(
            unlisted,
            [
                Stage::Camera,
                Stage::Accumulate,
                Stage::Mega,
                Stage::Quantize
            ]
        );
    }

    #[test]
    fn layout_names_round_trip() {
        for l in Layout::ALL {
            assert_eq!(Layout::from_name(l.name()), Some(l));
        }
        assert_eq!(Layout::from_name("auto"), None);
        assert!(Layout::PAPER.iter().all(|l| l.is_paper()));
        for w in Walk::ALL {
            assert_eq!(Walk::from_name(w.name()), Some(w));
        }
        assert_eq!(Walk::from_name("stackles"), None);
    }
}
