// The buffer layouts of kernels-ptx/src/types.rs, member for member. Prepended to every
// stage's module. Each struct is built of 16-byte groups (a vec3 then a scalar), so WGSL's
// storage layout gives the offsets #[repr(C)] gives; tests/layout.rs checks every offset
// and size against the Rust structs.

struct Ray {
    origin: vec3<f32>,
    // 1 while traced, 0 once the ray has missed.
    alive: u32,
    dir: vec3<f32>,
    // The path weight of a ray of the tree (tree_spawn.wgsl); 0 and unread in the chain.
    weight: f32,
}

struct Hit {
    point: vec3<f32>,
    t: f32,
    // Facing normal.
    normal: vec3<f32>,
    // Index of the sphere hit, or NO_HIT.
    sphere: u32,
}

struct Sphere {
    center: vec3<f32>,
    radius: f32,
    color: vec3<f32>,
    alpha: f32,
    specular: f32,
    shininess: f32,
    // Transmission kt and the index of refraction (the tree's split: tree.wgsl).
    transmission: f32,
    ior: f32,
}

// The bvh layout's hierarchy (kernels-ptx BvhNode / BvhSphere): depth first; an interior
// node (count 0) has its first child next and its second at `index`; a leaf covers
// `count` leaf-ordered spheres from slot `index`.
struct BvhNode {
    min: vec3<f32>,
    index: u32,
    max: vec3<f32>,
    count: u32,
}

struct BvhSphere {
    center: vec3<f32>,
    radius: f32,
}

struct Light {
    position: vec3<f32>,
    // OCCLUDERS_ALL (0): its shadow rays test every sphere; OCCLUDERS_OWN (1): only the
    // hit's own sphere, where the plan proved no other can block it.
    occluders: u32,
    color: vec3<f32>,
    _pad1: f32,
}

// Bound as a uniform: every member is a 16-aligned vec3 + scalar group or a scalar, and
// the trailing pad a scalar (a uniform array would need a 16-byte stride).
struct Params {
    cam_origin: vec3<f32>,
    tan_half_fov: f32,
    cam_forward: vec3<f32>,
    aspect: f32,
    cam_right: vec3<f32>,
    width: u32,
    cam_up: vec3<f32>,
    height: u32,
    ambient: vec3<f32>,
    num_spheres: u32,
    background: vec3<f32>,
    num_lights: u32,
    tile_x: u32,
    tile_y: u32,
    tile_width: u32,
    tile_height: u32,
    mask_words: u32,
    shared_spheres: u32,
    // INTERSECT_ROBUST or INTERSECT_TEXTBOOK: the root formulation of sphere_t_by.
    intersect: u32,
    // PRECISION_F32 or PRECISION_F64. The engine builds the f64 modules (sphere_f64.wgsl)
    // for PRECISION_F64, so the shaders never branch on it; it is kept for the layout.
    test_precision: u32,
    // ENCODE_LINEAR or ENCODE_SRGB, and the factor before it (encode.wgsl).
    encode: u32,
    exposure: f32,
    // The tree's step (TREE_FIRST, TREE_LAST) and cut-off (tree.wgsl).
    tree_step: u32,
    tree_prune: f32,
}

// One node of the tree (kernels-ptx Node): the weights of the local colour, the reflected
// and the transmitted child (0 where not spawned), and the first spawned child's index.
struct Node {
    weights: vec3<f32>,
    child: u32,
}

// The spheres [begin, end) one intersect or shadows dispatch folds: the engine splits the
// sphere list over several dispatches where the adapter bounds the loop iterations of an
// invocation (engine.rs, LoopBudget). Bound as its own small uniform, one slot per
// dispatch, so Params stays the layout every backend shares.
struct SphereRange {
    begin: u32,
    end: u32,
    _pad: vec2<u32>,
}

const TREE_FIRST: u32 = 1u;
const TREE_LAST: u32 = 2u;
const INTERSECT_ROBUST: u32 = 0u;
const INTERSECT_TEXTBOOK: u32 = 1u;

const PRECISION_F32: u32 = 0u;
const PRECISION_F64: u32 = 1u;

const NO_HIT: u32 = 0xffffffffu;

// Light::occluders (kernels-ptx OCCLUDERS_ALL / OCCLUDERS_OWN).
const OCCLUDERS_ALL: u32 = 0u;
const OCCLUDERS_OWN: u32 = 1u;

// The largest finite f32 stands for kernels-ptx's +inf ("no root"): WGSL has no infinity
// literal, and every real root compares below it as every real root compares below inf.
const T_NONE: f32 = 3.40282347e38;

// Threads per workgroup of every stage.
const WG_SIZE: u32 = 64u;
