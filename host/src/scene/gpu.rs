//! A scene in the shared kernel structs (f32), ready to upload to any backend.

use std::sync::{Arc, Mutex, OnceLock};

use strata_kernels::{mask_words, Light, Params, Sphere};

use crate::bvh::Bvh;
use crate::occluders::Occluders;

use super::{CameraBasis, Scene};

#[derive(Clone, Debug)]
pub struct GpuScene {
    pub spheres: Vec<Sphere>,
    pub lights: Vec<Light>,
    /// Whole-image parameters; the tile fields cover the whole image and are set per tile
    /// by the layered driver.
    pub params: Params,
    pub bounces: u32,
    /// `--tolerance`: the most a channel may differ from the render of every bounce for
    /// the deeper layers to be left out (crate::plan::Cut); 0 (the default here) is exact.
    pub tolerance: f64,
    /// `--specialise`: whether the backends take the kernels specialised for the scene's
    /// plan (the default) or the general ones.
    pub specialise: bool,
    /// The bvh layout's hierarchy, built on first use ([`GpuScene::bvh`]) and shared by
    /// clones; a caller that edits `spheres` afterwards must make a new GpuScene.
    bvh: OnceLock<Arc<Bvh>>,
    /// The plan's occluder proof ([`GpuScene::occluders`]), made on first use and shared
    /// by clones, under the same rule as `bvh`.
    occluders: OnceLock<Arc<Occluders>>,
    /// The last [`GpuScene::cut`] and what it read besides the spheres. The driver asks
    /// for the cut several times a frame and it reads every sphere, which with hundreds of
    /// thousands of spheres costs more than the frame on the GPU.
    cut: Memo<Mutex<Option<(CutKey, crate::plan::Cut)>>>,
    /// Whether some sphere has a highlight ([`GpuScene::any_specular`]).
    specular: Memo<OnceLock<bool>>,
    /// Whether some sphere transmits ([`GpuScene::glass`]): asked by every frame's
    /// session check.
    glass: Memo<OnceLock<bool>>,
}

/// A value made from the spheres on first use and kept for this GpuScene only, under the
/// rule of `bvh`: a clone starts without it, so a clone whose spheres are then edited
/// never sees the original's.
#[derive(Debug, Default)]
struct Memo<T>(T);

impl<T: Default> Clone for Memo<T> {
    fn clone(&self) -> Self {
        Memo::default()
    }
}

/// What [`crate::plan::Cut::of`] reads besides the spheres, bit for bit.
#[derive(Clone, Debug, PartialEq)]
struct CutKey {
    bounces: u32,
    tolerance: u64,
    ambient: [u32; 3],
    background: [u32; 3],
    lights: Vec<[u32; 3]>,
}

fn bits(v: [f32; 3]) -> [u32; 3] {
    v.map(f32::to_bits)
}

fn f32x3(v: glam::DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl GpuScene {
    /// `bounces` overrides the scene's max_bounces (the CLI's --bounces).
    pub fn new(scene: &Scene, bounces: u32) -> Self {
        let cam = CameraBasis::new(scene);
        let spheres = scene
            .spheres
            .iter()
            .map(|s| Sphere {
                center: f32x3(s.center),
                radius: s.radius as f32,
                color: f32x3(s.color),
                alpha: s.alpha as f32,
                specular: s.specular as f32,
                shininess: s.shininess as f32,
                transmission: s.transmission as f32,
                ior: s.ior as f32,
            })
            .collect::<Vec<_>>();
        let lights = scene
            .lights
            .iter()
            .map(|l| Light {
                position: f32x3(l.position),
                occluders: strata_kernels::OCCLUDERS_ALL,
                color: f32x3(l.color),
                _pad1: 0.0,
            })
            .collect::<Vec<_>>();
        let params = Params {
            cam_origin: f32x3(cam.origin),
            tan_half_fov: cam.tan_half_fov as f32,
            cam_forward: f32x3(cam.forward),
            aspect: cam.aspect as f32,
            cam_right: f32x3(cam.right),
            width: scene.width,
            cam_up: f32x3(cam.up),
            height: scene.height,
            ambient: f32x3(scene.ambient),
            num_spheres: spheres.len() as u32,
            background: f32x3(scene.background),
            num_lights: lights.len() as u32,
            tile_x: 0,
            tile_y: 0,
            tile_width: scene.width,
            tile_height: scene.height,
            mask_words: mask_words(lights.len() as u32),
            shared_spheres: 0,
            intersect: strata_kernels::INTERSECT_ROBUST,
            test_precision: strata_kernels::PRECISION_F32,
            encode: strata_kernels::ENCODE_LINEAR,
            exposure: 1.0,
            tree_step: 0,
            tree_prune: 0.0,
        };
        GpuScene {
            spheres,
            lights,
            params,
            bounces,
            tolerance: 0.0,
            specialise: true,
            bvh: OnceLock::new(),
            occluders: OnceLock::new(),
            cut: Memo::default(),
            specular: Memo::default(),
            glass: Memo::default(),
        }
    }

    /// The hierarchy over the spheres (built on all cores the first time it is asked for).
    pub fn bvh(&self) -> Arc<Bvh> {
        self.bvh
            .get_or_init(|| Arc::new(Bvh::build(&self.spheres, self.params.cam_origin)))
            .clone()
    }

    /// Per light, whether the plan proved it blocked only by the hit's own sphere
    /// (crate::occluders).
    pub fn occluders(&self) -> Arc<Occluders> {
        self.occluders
            .get_or_init(|| {
                Arc::new(Occluders::of(
                    &self.spheres,
                    &self.lights,
                    self.params.cam_origin,
                ))
            })
            .clone()
    }

    /// The lights as the backends upload them: with `Light::occluders` set to
    /// `OCCLUDERS_OWN` where the plan proved it, when the kernels are specialised; the
    /// general kernels (`--specialise off`) scan every sphere for every light. A flag
    /// already in `lights` is kept (`GpuScene::new` sets none; tests force one to show
    /// that the backends honour it).
    pub fn kernel_lights(&self) -> Vec<Light> {
        let mut lights = self.lights.clone();
        if self.specialise && !lights.is_empty() {
            let proof = self.occluders();
            for (k, l) in lights.iter_mut().enumerate() {
                if proof.own_only(k) {
                    l.occluders = strata_kernels::OCCLUDERS_OWN;
                }
            }
        }
        lights
    }

    /// Layers on the stack of one render: the primary hit and one per bounce.
    pub fn layers(&self) -> u32 {
        self.bounces + 1
    }

    /// Layers worth tracing ([`crate::plan::Cut`]): when no sphere reflects (every alpha
    /// 0) the unwind gives layer 0's colour exactly, whatever the later layers hold, so
    /// they are left out; with a tolerance, so are the layers that cannot move a channel
    /// by as much.
    pub fn traced_layers(&self) -> u32 {
        self.cut().layers
    }

    /// [`crate::plan::Cut::of`] this scene at its tolerance, computed again only when the
    /// bounces, the tolerance, the shading constants or the lights' colours changed.
    pub fn cut(&self) -> crate::plan::Cut {
        let key = CutKey {
            bounces: self.bounces,
            tolerance: self.tolerance.to_bits(),
            ambient: bits(self.params.ambient),
            background: bits(self.params.background),
            lights: self.lights.iter().map(|l| bits(l.color)).collect(),
        };
        // A poisoned memo only means a panic elsewhere mid-update: the value is recomputed.
        let mut memo = self.cut.0.lock().unwrap_or_else(|e| e.into_inner());
        match &*memo {
            Some((k, cut)) if *k == key => *cut,
            _ => {
                let cut = crate::plan::Cut::of(self, self.tolerance);
                *memo = Some((key, cut));
                cut
            }
        }
    }

    /// Whether some sphere has specular > 0.
    pub fn any_specular(&self) -> bool {
        *self
            .specular
            .0
            .get_or_init(|| self.spheres.iter().any(|s| s.specular > 0.0))
    }

    /// This scene rendered with `--tolerance tolerance`.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// The kernel features this scene's render needs: [`crate::plan::Features::ALL`] when
    /// specialisation is off.
    /// Whether some sphere transmits (docs/spec.md "Transmission"): the layered backends
    /// then trace a tree (host/src/layered/tree.rs).
    pub fn glass(&self) -> bool {
        *self
            .glass
            .0
            .get_or_init(|| self.spheres.iter().any(|s| s.transmission > 0.0))
    }

    pub fn features(&self) -> crate::plan::Features {
        if self.specialise {
            crate::plan::Features::of(self, self.traced_layers())
        } else {
            crate::plan::Features::ALL
        }
    }
}
