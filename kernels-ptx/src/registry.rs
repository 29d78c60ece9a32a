//! The registry every backend reads: the sphere layouts, the stages of a frame and the
//! CUDA kernels, each named once.
//!
//! A stage is declared once here: its [`Stage`] variant, whose name is its PTX entries'
//! first word, its WGSL file, its timing label and its report row; its arguments in order
//! with their types ([`Stage::args`]: CUDA's parameters and wgpu's bindings are both that
//! list, each leaving out what only the other takes); whether it has a work-list form and
//! its launch shape ([`Stage::launch`]); and its rows in [`KERNELS`] (one per PTX entry of
//! kernels-ptx/src/entry.rs). The CUDA backend launches a stage by its [`Variant`] with
//! the buffers named by [`Stage::args`]; the wgpu backend makes its bind group layouts
//! and bind groups from the same list. Tests check the table against entry.rs, the
//! shipped PTX and the WGSL files (tests/tests/stage_table.rs).
//!
//! Host only: the PTX build has no use for it (and must not grow from it).

use crate::types::{Params, Texel};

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
    BounceFused,
    /// A whole frame per pixel, composited forward (`--pipeline mega`).
    Mega,
    /// The 8-bit image, packed on the device for the read-back.
    Quantize,
    /// `--compact on`: the live rays into the next bounce's work list.
    Compact,
    /// The 8-bit image's exposure and sRGB encoding (`render --encode`, `--exposure`).
    Encode,
    /// The tree (stages/tree.rs, a scene with glass): each queue entry's node and the
    /// children counted per chunk.
    TreeSplit,
    /// The tree: the chunks' counts into their first children and the total.
    TreeScan,
    /// The tree: the next depth's queue, each entry's children in order.
    TreeSpawn,
    /// The tree's unwind: a depth's values from its local colours and the depth below's.
    TreeUnwind,
}

impl Stage {
    pub const ALL: [Stage; 16] = [
        Stage::Camera,
        Stage::Intersect,
        Stage::Shadows,
        Stage::Lighting,
        Stage::Reflect,
        Stage::Lerp,
        Stage::Accumulate,
        Stage::BounceFused,
        Stage::Mega,
        Stage::Quantize,
        Stage::Compact,
        Stage::Encode,
        Stage::TreeSplit,
        Stage::TreeScan,
        Stage::TreeSpawn,
        Stage::TreeUnwind,
    ];

    /// The stage's one name: the first word of its PTX entries' names, its WGSL file
    /// (shaders/NAME.wgsl, and NAME_bvh.wgsl for the bvh layout's own), its label in
    /// per-stage timings (`strata bench`, `render --timings`) and its report column.
    pub const fn name(self) -> &'static str {
        match self {
            Stage::Camera => "camera",
            Stage::Intersect => "intersect",
            Stage::Shadows => "shadows",
            Stage::Lighting => "lighting",
            Stage::Reflect => "reflect",
            Stage::Lerp => "lerp",
            Stage::Accumulate => "accumulate",
            Stage::BounceFused => "bounce_fused",
            Stage::Mega => "mega",
            Stage::Quantize => "quantize",
            Stage::Compact => "compact",
            Stage::Encode => "encode",
            Stage::TreeSplit => "tree_split",
            Stage::TreeScan => "tree_scan",
            Stage::TreeSpawn => "tree_spawn",
            Stage::TreeUnwind => "tree_unwind",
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

/// A buffer a stage takes, by the name its parameter has in entry.rs and its variable in
/// the WGSL files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Buf {
    /// The tile's [`crate::Params`] (a uniform on wgpu).
    Params,
    Rays,
    Hits,
    Spheres,
    Lights,
    /// The shadow masks, `mask_words` words a pixel.
    Mask,
    /// The bounce's layer texels.
    Layer,
    /// The image a layer is folded into, or read from (quantize).
    Image,
    /// The packed 8-bit image (`quantize::rgb8_word`).
    Rgb8,
    /// The work list compact appends to.
    Next,
    /// The megakernel's bounce count (one u32).
    Bounces,
    /// The bvh layout's hierarchy: its nodes, their count (CUDA; wgpu reads the array's
    /// length), each node's escape index (the stackless walk), the leaf-ordered spheres
    /// and their original indices.
    Nodes,
    NodeCount,
    Escape,
    LeafSpheres,
    Ids,
    /// wgpu's sphere range of one dispatch (loops.rs there; a uniform).
    Range,
    /// wgpu's work list read by `list_dispatch`, and the indirect dispatch arguments it
    /// writes (compact.wgsl).
    List,
    DispatchArgs,
    /// The tree's nodes of one depth ([`crate::Node`], one per queue entry, in a layer).
    Tree,
    /// The tree's children per chunk, then each chunk's first child and the total.
    Sums,
    /// The tree's next queue, written by spawn and then copied into the rays.
    Spawned,
    /// The unwound values of the depth below (the tree's unwind reads its children's).
    Deeper,
}

impl Buf {
    /// The parameter's name in entry.rs and the variable's in the WGSL files.
    pub const fn name(self) -> &'static str {
        match self {
            Buf::Params => "params",
            Buf::Rays => "rays",
            Buf::Hits => "hits",
            Buf::Spheres => "spheres",
            Buf::Lights => "lights",
            Buf::Mask => "mask",
            Buf::Layer => "layer",
            Buf::Image => "image",
            Buf::Rgb8 => "rgb8",
            Buf::Next => "next",
            Buf::Bounces => "bounces",
            Buf::Nodes => "nodes",
            Buf::NodeCount => "node_count",
            Buf::Escape => "escape",
            Buf::LeafSpheres => "leaf_spheres",
            Buf::Ids => "ids",
            Buf::Range => "range",
            Buf::List => "list",
            Buf::DispatchArgs => "args",
            Buf::Tree => "tree",
            Buf::Sums => "sums",
            Buf::Spawned => "spawned",
            Buf::Deeper => "deeper",
        }
    }

    /// The element type (the pointee of the PTX entry's parameter).
    pub const fn element(self) -> &'static str {
        match self {
            Buf::Params => "Params",
            Buf::Rays => "Ray",
            Buf::Hits => "Hit",
            Buf::Spheres => "Sphere",
            Buf::Lights => "Light",
            Buf::Layer | Buf::Image | Buf::Deeper => "Texel",
            Buf::Tree => "Node",
            Buf::Spawned => "Ray",
            Buf::Sums => "u32",
            Buf::Nodes => "BvhNode",
            Buf::LeafSpheres => "BvhSphere",
            Buf::Range => "SphereRange",
            Buf::Mask | Buf::Rgb8 | Buf::Next | Buf::Bounces | Buf::NodeCount => "u32",
            Buf::Escape | Buf::Ids | Buf::List | Buf::DispatchArgs => "u32",
        }
    }

    /// The variable's type in WGSL.
    pub const fn wgsl_type(self) -> &'static str {
        match self {
            Buf::Params => "Params",
            Buf::Range => "SphereRange",
            Buf::Rays => "array<Ray>",
            Buf::Hits => "array<Hit>",
            Buf::Spheres => "array<Sphere>",
            Buf::Lights => "array<Light>",
            Buf::Layer | Buf::Image | Buf::Deeper => "array<vec4<f32>>",
            Buf::Tree => "array<Node>",
            Buf::Spawned => "array<Ray>",
            Buf::Sums => "array<u32>",
            Buf::Nodes => "array<BvhNode>",
            Buf::LeafSpheres => "array<BvhSphere>",
            // Appended to by atomic adds.
            Buf::Next => "array<atomic<u32>>",
            Buf::Mask | Buf::Rgb8 | Buf::Bounces | Buf::NodeCount => "array<u32>",
            Buf::Escape | Buf::Ids | Buf::List | Buf::DispatchArgs => "array<u32>",
        }
    }

    /// Bound as a uniform on wgpu (else as a storage buffer).
    pub const fn uniform(self) -> bool {
        matches!(self, Buf::Params | Buf::Range)
    }
}

/// Which backends pass an argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum On {
    Both,
    Cuda,
    Wgpu,
}

/// One argument of a stage: the buffer, whether the stage writes it, who passes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Arg {
    pub buf: Buf,
    pub write: bool,
    pub on: On,
}

impl Arg {
    pub const fn cuda(self) -> bool {
        !matches!(self.on, On::Wgpu)
    }
    pub const fn wgpu(self) -> bool {
        !matches!(self.on, On::Cuda)
    }
}

const fn r(buf: Buf) -> Arg {
    Arg {
        buf,
        write: false,
        on: On::Both,
    }
}
const fn rw(buf: Buf) -> Arg {
    Arg {
        buf,
        write: true,
        on: On::Both,
    }
}
const fn only(on: On, a: Arg) -> Arg {
    Arg { on, ..a }
}

/// Which threads a launch has and what they take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threads {
    /// One thread per tile pixel, or per entry of the active work list.
    Pixels,
    /// One per tile pixel taken in packet order (`packet::packet_pixel`: a warp takes an
    /// 8x4 block), or per entry of the work list (the fused bounce may spread an entry
    /// over a group of lanes: stages/spread.rs).
    Packets,
    /// One per packed 8-bit output word, launched over the tile's pixels.
    Words,
    /// One per chunk of [`crate::tree::TREE_CHUNK`] tile entries (the tree's queue).
    Chunks,
    /// A single thread (the tree's scan of the chunk counts).
    One,
}

impl Threads {
    /// Threads of a launch over a tile (or a tree queue) of `entries` entries.
    pub const fn count(self, entries: u32) -> u32 {
        match self {
            Threads::Pixels | Threads::Packets | Threads::Words => entries,
            Threads::Chunks => crate::tree::chunks(entries),
            Threads::One => 1,
        }
    }
}

/// The dynamic shared (workgroup) memory a launch needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shared {
    None,
    /// The layout's sphere cache ([`Layout::shared_spheres`]): intersect and shadows over
    /// the flat list.
    Spheres,
    /// compact's block scan: a word per thread and the block's run start.
    Scan,
}

/// A stage's launch shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Launch {
    pub threads: Threads,
    pub shared: Shared,
}

const P: Arg = r(Buf::Params);

/// A `&'static [Arg]` of const-evaluated arguments (a call in a slice literal is not
/// promoted to a static by itself).
macro_rules! args {
    ($($a:expr),* $(,)?) => {{
        const ARGS: &[Arg] = &[$($a),*];
        ARGS
    }};
}

impl Stage {
    /// The stage's arguments in order, `params` first: a CUDA kernel's parameters are the
    /// [`Arg::cuda`] ones (a work-list kernel takes the list after `params`), a WGSL
    /// module's group 0 bindings 0, 1, ... the [`Arg::wgpu`] ones (the list is group 1).
    /// `walk`: Some for the bvh layout's own kernels and modules, which walk the
    /// hierarchy ([`Stage::walks`]); None over the flat sphere list.
    pub const fn args(self, walk: Option<Walk>) -> &'static [Arg] {
        use Buf::*;
        const NODE_COUNT: Arg = only(On::Cuda, r(NodeCount));
        const ESCAPE: Arg = only(On::Cuda, r(Escape));
        match (self, walk) {
            (Stage::Camera, _) => args![P, rw(Rays)],
            (Stage::Intersect, None) => {
                args![P, r(Rays), r(Spheres), rw(Hits), only(On::Wgpu, r(Range))]
            }
            (Stage::Intersect, Some(Walk::Stack)) => args![
                P,
                r(Rays),
                r(Nodes),
                NODE_COUNT,
                r(LeafSpheres),
                r(Ids),
                r(Spheres),
                rw(Hits),
            ],
            (Stage::Intersect, Some(Walk::Stackless)) => args![
                P,
                r(Rays),
                r(Nodes),
                NODE_COUNT,
                ESCAPE,
                r(LeafSpheres),
                r(Ids),
                r(Spheres),
                rw(Hits),
            ],
            (Stage::Shadows, None) => args![
                P,
                r(Hits),
                r(Spheres),
                r(Lights),
                rw(Mask),
                only(On::Wgpu, r(Range)),
            ],
            // wgpu's module declares the ids for bvh.wgsl's closest-hit walk, which this
            // stage does not call: bound, never read.
            (Stage::Shadows, Some(Walk::Stack)) => args![
                P,
                r(Hits),
                r(Nodes),
                NODE_COUNT,
                r(LeafSpheres),
                r(Lights),
                r(Spheres),
                rw(Mask),
                only(On::Wgpu, r(Ids)),
            ],
            (Stage::Shadows, Some(Walk::Stackless)) => args![
                P,
                r(Hits),
                r(Nodes),
                NODE_COUNT,
                ESCAPE,
                r(LeafSpheres),
                r(Lights),
                r(Spheres),
                rw(Mask),
            ],
            (Stage::Lighting, _) => args![
                P,
                r(Rays),
                r(Hits),
                r(Spheres),
                r(Lights),
                r(Mask),
                rw(Layer)
            ],
            (Stage::Reflect, _) => args![P, rw(Rays), r(Hits), r(Spheres)],
            (Stage::Lerp | Stage::Accumulate, _) => args![P, rw(Image), r(Layer)],
            (Stage::BounceFused, None) => args![P, rw(Rays), r(Spheres), r(Lights), rw(Layer)],
            // wgpu's alone: CUDA's fused bounce walks the flat list on every layout.
            (Stage::BounceFused, Some(_)) => args![
                P,
                rw(Rays),
                r(Spheres),
                r(Lights),
                rw(Layer),
                r(Nodes),
                r(LeafSpheres),
                r(Ids),
            ],
            (Stage::Mega, _) => args![P, r(Bounces), r(Spheres), r(Lights), rw(Image)],
            (Stage::Quantize, _) => args![P, r(Image), rw(Rgb8)],
            (Stage::Compact, _) => args![P, r(Rays), rw(Next)],
            (Stage::Encode, _) => args![P, rw(Image)],
            (Stage::TreeSplit, _) => {
                args![P, r(Rays), r(Hits), r(Spheres), rw(Tree), rw(Sums)]
            }
            (Stage::TreeScan, _) => args![P, rw(Sums)],
            (Stage::TreeSpawn, _) => args![
                P,
                r(Rays),
                r(Hits),
                r(Spheres),
                rw(Tree),
                r(Sums),
                rw(Spawned)
            ],
            (Stage::TreeUnwind, _) => args![P, r(Tree), rw(Layer), r(Deeper)],
        }
    }

    /// The function of one texel of a stage over the image alone (arguments `params` and
    /// the image, rewritten in place; every tile pixel; no work-list form): the host's
    /// `Backend::texel_stage` runs any such stage, the CPU backend by mapping this over the
    /// tile, the GPU backends by launching the stage's kernel or module by its name. None
    /// for every other stage, each of which has its own `Backend` method.
    pub fn texel(self) -> Option<fn(&Params, Texel) -> Texel> {
        match self {
            Stage::Camera
            | Stage::Intersect
            | Stage::Shadows
            | Stage::Lighting
            | Stage::Reflect
            | Stage::Lerp
            | Stage::Accumulate
            | Stage::BounceFused
            | Stage::Mega
            | Stage::Quantize
            | Stage::Compact
            | Stage::TreeSplit
            | Stage::TreeScan
            | Stage::TreeSpawn
            | Stage::TreeUnwind => None,
            Stage::Encode => Some(crate::stages::encode::encode),
        }
    }

    /// Whether the bvh layout has its own kernels or modules of this stage, which walk the
    /// hierarchy (their own arguments and, on wgpu, file NAME_bvh.wgsl).
    pub const fn walks(self) -> bool {
        matches!(self, Stage::Intersect | Stage::Shadows | Stage::BounceFused)
    }

    pub const fn launch(self) -> Launch {
        let threads = match self {
            Stage::BounceFused | Stage::Compact => Threads::Packets,
            Stage::Quantize => Threads::Words,
            Stage::TreeSplit | Stage::TreeSpawn => Threads::Chunks,
            Stage::TreeScan => Threads::One,
            _ => Threads::Pixels,
        };
        let shared = match self {
            Stage::Intersect | Stage::Shadows => Shared::Spheres,
            Stage::Compact => Shared::Scan,
            _ => Shared::None,
        };
        Launch { threads, shared }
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
    /// Some: a kernel that walks the hierarchy this way; None: walks none.
    pub walk: Option<Walk>,
}

impl Kernel {
    /// The CUDA arguments of this kernel, `params` first, without the work list.
    pub fn args(&self) -> impl Iterator<Item = Arg> {
        self.stage
            .args(self.walk)
            .iter()
            .copied()
            .filter(|a| a.cuda())
    }

    /// The parameters the host passes (the work list included), checked against the PTX's
    /// parameter list when the module loads and before every launch.
    pub fn params(&self) -> usize {
        self.args().count() + self.listed as usize
    }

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
) -> Kernel {
    Kernel {
        name,
        stage,
        layouts,
        listed,
        specular,
        walk: None,
    }
}

/// A bvh layout kernel of `stage` that walks the hierarchy by `walk`.
const fn w(name: &'static str, stage: Stage, walk: Walk, listed: bool) -> Kernel {
    Kernel {
        walk: Some(walk),
        ..k(name, stage, Only(Layout::Bvh), listed, None)
    }
}

use Layouts::{Every, Only};

/// Every PTX entry point. The names follow one rule (tested): the stage's name, the
/// layout's for a kernel of one layout, `_stackless` for the hierarchy's stackless walk,
/// `_listed` over a work list, `_nospec` without the highlight term; compact over every
/// pixel is `compact_all`.
#[rustfmt::skip]
pub const KERNELS: [Kernel; 43] = [
    //  name                            stage               layouts                    listed specular
    k("camera",                         Stage::Camera,      Every,                     false, None),
    k("intersect_naive",                Stage::Intersect,   Only(Layout::Naive),       false, None),
    k("intersect_incremental",          Stage::Intersect,   Only(Layout::Incremental), false, None),
    k("intersect_hybrid",               Stage::Intersect,   Only(Layout::Hybrid),      false, None),
    w("intersect_bvh",                 Stage::Intersect,   Walk::Stack,               false),
    w("intersect_bvh_stackless",       Stage::Intersect,   Walk::Stackless,           false),
    k("shadows_naive",                  Stage::Shadows,     Only(Layout::Naive),       false, None),
    k("shadows_incremental",            Stage::Shadows,     Only(Layout::Incremental), false, None),
    k("shadows_hybrid",                 Stage::Shadows,     Only(Layout::Hybrid),      false, None),
    w("shadows_bvh",                   Stage::Shadows,     Walk::Stack,               false),
    w("shadows_bvh_stackless",         Stage::Shadows,     Walk::Stackless,           false),
    k("lighting",                       Stage::Lighting,    Every,                     false, Some(true)),
    k("lighting_nospec",                Stage::Lighting,    Every,                     false, Some(false)),
    k("reflect",                        Stage::Reflect,     Every,                     false, None),
    k("lerp",                           Stage::Lerp,        Every,                     false, None),
    k("accumulate",                     Stage::Accumulate,  Every,                     false, None),
    k("bounce_fused",                   Stage::BounceFused, Every,                     false, Some(true)),
    k("bounce_fused_nospec",            Stage::BounceFused, Every,                     false, Some(false)),
    k("mega",                           Stage::Mega,        Every,                     false, None),
    k("quantize",                       Stage::Quantize,    Every,                     false, None),
    k("compact_all",                    Stage::Compact,     Every,                     false, None),
    k("compact_listed",                 Stage::Compact,     Every,                     true,  None),
    k("encode",                         Stage::Encode,      Every,                     false, None),
    k("tree_split",                     Stage::TreeSplit,   Every,                     false, None),
    k("tree_scan",                      Stage::TreeScan,    Every,                     false, None),
    k("tree_spawn",                     Stage::TreeSpawn,   Every,                     false, None),
    k("tree_unwind",                    Stage::TreeUnwind,  Every,                     false, None),
    k("intersect_naive_listed",         Stage::Intersect,   Only(Layout::Naive),       true,  None),
    k("intersect_incremental_listed",   Stage::Intersect,   Only(Layout::Incremental), true,  None),
    k("intersect_hybrid_listed",        Stage::Intersect,   Only(Layout::Hybrid),      true,  None),
    w("intersect_bvh_listed",          Stage::Intersect,   Walk::Stack,               true),
    w("intersect_bvh_stackless_listed",Stage::Intersect,   Walk::Stackless,           true),
    k("shadows_naive_listed",           Stage::Shadows,     Only(Layout::Naive),       true,  None),
    k("shadows_incremental_listed",     Stage::Shadows,     Only(Layout::Incremental), true,  None),
    k("shadows_hybrid_listed",          Stage::Shadows,     Only(Layout::Hybrid),      true,  None),
    w("shadows_bvh_listed",            Stage::Shadows,     Walk::Stack,               true),
    w("shadows_bvh_stackless_listed",  Stage::Shadows,     Walk::Stackless,           true),
    k("lighting_listed",                Stage::Lighting,    Every,                     true,  Some(true)),
    k("lighting_listed_nospec",         Stage::Lighting,    Every,                     true,  Some(false)),
    k("reflect_listed",                 Stage::Reflect,     Every,                     true,  None),
    k("lerp_listed",                    Stage::Lerp,        Every,                     true,  None),
    k("bounce_fused_listed",            Stage::BounceFused, Every,                     true,  Some(true)),
    k("bounce_fused_listed_nospec",     Stage::BounceFused, Every,                     true,  Some(false)),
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
#[path = "registry_tests.rs"]
mod tests;
