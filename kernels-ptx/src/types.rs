//! The buffer layouts every backend shares: CPU, CUDA (these very structs) and wgpu (the
//! WGSL declarations in wgpu-fallback/shaders/types.wgsl, checked against these by a test).
//!
//! Each struct is made of 16-byte groups: a `[f32; 3]` is always followed by one 4-byte
//! scalar, so the layout is the same under `#[repr(C)]` and WGSL's storage rules (where a
//! vec3 is 16-aligned and a following scalar packs into its tail), and a thread reads each
//! group with one 16-byte load.

#[cfg(not(target_os = "cuda"))]
use bytemuck::{Pod, Zeroable};

/// `Hit::sphere` of a ray that hit nothing (or was already dead).
pub const NO_HIT: u32 = u32::MAX;

/// One ray per pixel of the tile. A ray dies when it misses; dead rays are skipped by
/// every stage and write an all-zero layer.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(not(target_os = "cuda"), derive(Pod, Zeroable))]
pub struct Ray {
    pub origin: [f32; 3],
    /// 1 while the ray is traced, 0 once it has missed.
    pub alive: u32,
    /// Unit length.
    pub dir: [f32; 3],
    /// The product of the weights from the camera to this ray: written by the tree's
    /// spawn (stages/tree.rs) for its cut-off; 0 wherever the chain makes a ray (unread).
    pub weight: f32,
}

/// The closest intersection of a pixel's ray (intersect writes it; shadows, lighting and
/// reflect read it).
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(not(target_os = "cuda"), derive(Pod, Zeroable))]
pub struct Hit {
    pub point: [f32; 3],
    pub t: f32,
    /// Facing normal: flipped towards the ray when it leaves a sphere from inside.
    pub normal: [f32; 3],
    /// Index of the sphere hit, or [`NO_HIT`].
    pub sphere: u32,
}

#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(not(target_os = "cuda"), derive(Pod, Zeroable))]
pub struct Sphere {
    pub center: [f32; 3],
    pub radius: f32,
    pub color: [f32; 3],
    /// Reflectivity in [0, 1]: the weight of the reflected colour.
    pub alpha: f32,
    pub specular: f32,
    pub shininess: f32,
    /// Transmission kt in [0, 1] (docs/spec.md "Transmission"); 0 for an opaque sphere,
    /// whose hits the chain's stages handle alone.
    pub transmission: f32,
    /// Index of refraction (> 0), read only where `transmission` > 0.
    pub ior: f32,
}

#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(not(target_os = "cuda"), derive(Pod, Zeroable))]
pub struct Light {
    pub position: [f32; 3],
    /// Which spheres its shadow rays test: [`OCCLUDERS_ALL`], or [`OCCLUDERS_OWN`] where
    /// the plan proved that no sphere but the hit one can block it (host/src/plan.rs).
    pub occluders: u32,
    pub color: [f32; 3],
    pub _pad1: f32,
}

/// `Light::occluders`: every sphere (the general kernels, and any light not proved).
pub const OCCLUDERS_ALL: u32 = 0;
/// `Light::occluders`: the hit's own sphere only. The plan sets it where no other sphere
/// comes within its margin of a segment from any sphere to the light, so the other tests
/// could only say "not blocked"; any-hit does not depend on what it skips.
pub const OCCLUDERS_OWN: u32 = 1;

/// A node of the bounding volume hierarchy of the bvh layout (built on the host,
/// host/src/bvh.rs), stored depth first: an interior node's first child is the node right
/// after it, its second child at `index`. A leaf covers `count` spheres of the leaf-ordered
/// arrays ([`BvhSphere`] and their original indices) from slot `index`.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(not(target_os = "cuda"), derive(Pod, Zeroable))]
pub struct BvhNode {
    /// The box around the node's spheres, padded (see host/src/bvh.rs) so that rounding
    /// in the traversal never culls a sphere the intersection test would report.
    pub min: [f32; 3],
    pub index: u32,
    pub max: [f32; 3],
    /// Spheres in a leaf; 0 for an interior node.
    pub count: u32,
}

/// A sphere's geometry in leaf order (the bvh layout's copy, 16 bytes: one load).
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(not(target_os = "cuda"), derive(Pod, Zeroable))]
pub struct BvhSphere {
    pub center: [f32; 3],
    pub radius: f32,
}

/// One layer texel (and the final image's): rgb = local colour, a = alpha.
pub type Texel = [f32; 4];

/// Everything a launch needs besides the buffers: the camera basis (computed on the host
/// in f64, SPEC "Camera"), the shading constants, the counts, and the tile of the image
/// this launch covers (one thread per tile pixel; large images are rendered tile by tile).
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(not(target_os = "cuda"), derive(Pod, Zeroable))]
pub struct Params {
    pub cam_origin: [f32; 3],
    /// tan(fov_y / 2)
    pub tan_half_fov: f32,
    pub cam_forward: [f32; 3],
    /// width / height
    pub aspect: f32,
    pub cam_right: [f32; 3],
    pub width: u32,
    pub cam_up: [f32; 3],
    pub height: u32,
    pub ambient: [f32; 3],
    pub num_spheres: u32,
    pub background: [f32; 3],
    pub num_lights: u32,
    /// Top-left pixel of the tile.
    pub tile_x: u32,
    pub tile_y: u32,
    pub tile_width: u32,
    pub tile_height: u32,
    /// u32 words of shadow mask per pixel: ceil(num_lights / 32).
    pub mask_words: u32,
    /// Spheres staged in shared memory: the batch size of the incremental layout, the
    /// prefix held by the hybrid layout; unused by the naive layout and the CPU.
    pub shared_spheres: u32,
    /// Which sphere-root formulation the closest-hit and shadow tests use:
    /// [`INTERSECT_ROBUST`] (0, the default) or [`INTERSECT_TEXTBOOK`].
    pub intersect: u32,
    /// The arithmetic of the sphere test (closest hit, shadow rays, the bvh layout's
    /// leaves): [`PRECISION_F32`] (0, the default) or [`PRECISION_F64`].
    pub test_precision: u32,
    /// The 8-bit image's encoding (stages/encode.rs, `render --encode`): [`ENCODE_LINEAR`]
    /// (0, SPEC "Output") or [`ENCODE_SRGB`].
    pub encode: u32,
    /// The factor every channel is multiplied by before the encoding (`--exposure E`:
    /// 2^E). `GpuScene::new` sets 1; the encode stage runs only where it changes a texel.
    pub exposure: f32,
    /// The tree's step (stages/tree.rs): [`TREE_FIRST`] at the primary depth (the rays'
    /// weights are 1), [`TREE_LAST`] at the deepest (no child is spawned); 0 elsewhere and
    /// in every chain launch.
    pub tree_step: u32,
    /// The tree's cut-off: a child whose path weight is at most this is not spawned (its
    /// subtree could not move a channel by the tolerance's share); 0 keeps every child of
    /// weight > 0.
    pub tree_prune: f32,
}

impl Params {
    /// Pixels (threads, rays) in the tile.
    #[inline(always)]
    pub fn tile_pixels(&self) -> u32 {
        self.tile_width * self.tile_height
    }
}

/// `Params::intersect`: Ray Tracing Gems ch. 7 roots (`intersect::sphere_t`).
pub const INTERSECT_ROBUST: u32 = 0;
/// `Params::intersect`: the textbook quadratic, b^2 - 4ac and (-b +- sqrt) / 2a
/// (`intersect::sphere_t_textbook`), kept to show what the robust form buys.
pub const INTERSECT_TEXTBOOK: u32 = 1;

/// `Params::test_precision`: the sphere test in f32, as every other stage.
pub const PRECISION_F32: u32 = 0;
/// `Params::test_precision`: the sphere test (f = o - c, b, c = |f|^2 - r^2, the roots, the
/// hit point and normal) in f64 from the f32 buffers, rounded back to f32
/// (`intersect::SphereTest`); the buffers and the other stages stay f32.
pub const PRECISION_F64: u32 = 1;

/// `Params::encode`: the linear values, as SPEC "Output" writes them.
pub const ENCODE_LINEAR: u32 = 0;
/// `Params::encode`: the sRGB transfer function (IEC 61966-2-1).
pub const ENCODE_SRGB: u32 = 1;

/// `Params::tree_step`: the camera's rays (path weight 1).
pub const TREE_FIRST: u32 = 1;
/// `Params::tree_step`: the deepest layer, whose hits spawn no children.
pub const TREE_LAST: u32 = 2;

/// One node of the tree (a ray of a depth's queue, stages/tree.rs): the weights of its
/// local colour, its reflected and its transmitted child (a child's weight 0 where it
/// was not spawned), and the queue index of its first spawned child at the next depth.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(not(target_os = "cuda"), derive(Pod, Zeroable))]
pub struct Node {
    pub weights: [f32; 3],
    pub child: u32,
}

impl Node {
    /// The node a tree layer's texel holds (the child index in the alpha's bits).
    #[inline(always)]
    pub fn from_texel(t: Texel) -> Node {
        Node {
            weights: [t[0], t[1], t[2]],
            child: t[3].to_bits(),
        }
    }

    #[inline(always)]
    pub fn to_texel(self) -> Texel {
        let [a, b, c] = self.weights;
        [a, b, c, f32::from_bits(self.child)]
    }
}

/// Words of shadow mask needed for `lights` lights.
pub const fn mask_words(lights: u32) -> u32 {
    lights.div_ceil(32)
}

// The sizes the WGSL declarations and the CUDA launches rely on.
const _: () = {
    assert!(core::mem::size_of::<Ray>() == 32);
    assert!(core::mem::size_of::<Hit>() == 32);
    assert!(core::mem::size_of::<Sphere>() == 48);
    assert!(core::mem::size_of::<Light>() == 32);
    assert!(core::mem::size_of::<Params>() == 144);
    assert!(core::mem::size_of::<BvhNode>() == 32);
    assert!(core::mem::size_of::<BvhSphere>() == 16);
    assert!(core::mem::size_of::<Node>() == core::mem::size_of::<Texel>());
    assert!(core::mem::align_of::<Params>() == 16);
};
