//! The plan of a render, made from the scene (and the options) before anything is
//! launched: which stages and terms the scene needs, how many layers can still change a
//! pixel under `--tolerance`, and how the bounces run. `strata info` and `strata render
//! --plan` print it; the driver traces [`Plan::layers`] layers, and the backends take the
//! kernels specialised for [`Features`] at session start.
//!
//! The bounce cut-off (docs/spec.md, "Bounce cut-off"): the pixel of Algorithm 1 is
//! `sum_i w_i (1 - a_i) local_i` with `w_i` the product of the alphas of the hits before
//! hit i. Leaving out every layer from L on replaces `w_L trace(L)` by 0, and since every
//! trace value is a convex combination of local colours, the background and black, each
//! channel of it lies in [0, R] with R the largest local colour any hit can return or the
//! background. So the cut changes a channel by at most `alpha_max^L * R`.

use std::fmt;

use strata_kernels::{Light, Params, Sphere};

use crate::occluders::{self, Occluders};
use crate::scene::gpu::GpuScene;

/// `--tolerance`'s default: half an 8-bit level, the most a linear value may move and
/// still round to the same level when it sat at a level's centre.
pub const DEFAULT_TOLERANCE: f64 = 0.5 / 255.0;

/// What the kernels of a plan must contain: each `false` is code a specialised kernel
/// leaves out, and leaving it out changes no pixel (it could not run or adds zero).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Features {
    /// Some light exists: the shadow stage runs and lighting loops over lights.
    pub shadows: bool,
    /// Some sphere has specular > 0 (and some light exists): the highlight term.
    pub specular: bool,
    /// More than one layer is traced: the reflect stage runs.
    pub reflect: bool,
}

impl Features {
    /// Everything: the general kernels, which serve every scene.
    pub const ALL: Features = Features {
        shadows: true,
        specular: true,
        reflect: true,
    };

    pub fn of(scene: &GpuScene, layers: u32) -> Features {
        let shadows = !scene.lights.is_empty();
        Features {
            shadows,
            specular: shadows && scene.any_specular(),
            reflect: layers > 1,
        }
    }
}

/// The layers a render traces and the error its cut-off allows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cut {
    /// Layers traced: 1 ..= max_bounces + 1.
    pub layers: u32,
    /// Layers the scene asks for: max_bounces + 1.
    pub max_layers: u32,
    /// The most any channel of any pixel differs from the render of all `max_layers`
    /// (in exact arithmetic): 0 when nothing that could matter is left out. The sum of
    /// the two below.
    pub bound: f64,
    /// What the layers left out could add: alpha_max^layers R (0 when none is).
    pub depth_bound: f64,
    /// What a tree's cut branches could add, together (0 where none is cut).
    pub branch_bound: f64,
    /// The largest alpha + transmission of any sphere: the most a hit's children weigh.
    pub alpha_max: f64,
    /// The largest channel any trace can return (R above).
    pub radiance_max: f64,
    /// A tree's branch cut-off: a child whose path weight is at most this is not traced
    /// (`Params::tree_prune`); 0 keeps every child of weight > 0, and a chain has none.
    pub prune: f64,
}

/// The largest channel value of any local colour, the background, or black (0): every
/// value a trace returns is a convex combination of these, per channel.
pub fn radiance_bound(params: &Params, spheres: &[Sphere], lights: &[Light]) -> f64 {
    let mut r = 0.0f64;
    for c in 0..3 {
        r = r.max(params.background[c] as f64);
        for s in spheres {
            // max(0, n.L) <= 1 and max(0, n.H)^shininess <= 1, with every colour >= 0.
            let mut local = s.color[c] as f64 * params.ambient[c] as f64;
            for l in lights {
                local += (s.color[c] as f64 + s.specular as f64) * l.color[c] as f64;
            }
            r = r.max(local);
        }
    }
    r
}

impl Cut {
    /// The fewest layers (never more than `max_layers`) whose bound is 0 or below
    /// `tolerance`; `tolerance` 0 leaves out only what adds exactly nothing.
    pub fn of(scene: &GpuScene, tolerance: f64) -> Cut {
        let max_layers = scene.bounces + 1;
        // A hit's children weigh alpha + kt F + kt (1 - F) = alpha + kt together (the
        // chain's alpha where nothing transmits), so the weights of a pixel's rays at
        // depth L sum to at most alpha_max^L, tree or chain.
        let alpha_max = scene
            .spheres
            .iter()
            .map(|s| s.alpha as f64 + s.transmission as f64)
            .fold(0.0, f64::max);
        let radiance_max = radiance_bound(&scene.params, &scene.spheres, &scene.lights);
        let bound = |layers: u32| alpha_max.powi(layers as i32) * radiance_max;
        // A tree spends half the tolerance on its depth, half on its branches (below).
        let glass = scene.glass();
        let depth_tolerance = if glass { tolerance / 2.0 } else { tolerance };
        // Exactly nothing only from a zero factor: alpha_max^L underflowing f64 is not 0,
        // and what f32 then makes of those layers need not be either.
        let nothing = alpha_max == 0.0 || radiance_max == 0.0;
        let layers = (1..max_layers)
            .find(|&l| nothing || bound(l) < depth_tolerance)
            .unwrap_or(max_layers);
        // A tree of `layers` depths has fewer than 2^layers rays a pixel: cutting every
        // child whose path weight W has W R at most (T / 2) / 2^layers moves a channel by
        // less than T / 2 in all.
        let prune = match glass && tolerance > 0.0 && radiance_max > 0.0 {
            true => depth_tolerance / (2f64.powi(layers as i32) * radiance_max),
            false => 0.0,
        };
        let depth_bound = if layers < max_layers {
            bound(layers)
        } else {
            0.0
        };
        // The cut branches move a channel by less than T / 2 (prune R 2^layers), where
        // anything is cut (2^layers overflowing f64 leaves a prune of 0, and no bound).
        let branch_bound = if prune > 0.0 { depth_tolerance } else { 0.0 };
        Cut {
            layers,
            max_layers,
            bound: depth_bound + branch_bound,
            depth_bound,
            branch_bound,
            alpha_max,
            radiance_max,
            prune,
        }
    }
}

/// The whole plan of one render.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub features: Features,
    pub cut: Cut,
    pub tolerance: f64,
    /// Lights and spheres, for the report.
    pub lights: usize,
    pub specular_spheres: usize,
    /// The sphere layout (`choose_layout` under auto), and why; None where no backend
    /// was chosen (`strata info` lists each backend's).
    pub layout: Option<String>,
    /// `--pipeline`.
    pub pipeline: String,
    /// `--compact` (`choose_compact` under auto), and why; None where no backend was
    /// chosen (`strata info` lists each backend's).
    pub compact: Option<String>,
    /// The arithmetic of the stages (`--precision` where it exists).
    pub precision: String,
    /// How the layers are combined (the layer stack; `--accumulate` where it exists).
    pub accumulate: String,
    /// `--intersect`.
    pub intersect: String,
    /// Whether the backends take the kernels specialised for [`Plan::features`]
    /// (`--specialise`), or the general ones.
    pub specialise: bool,
    /// Per light, whether no sphere but the hit one can block it (crate::occluders): its
    /// shadow rays test that sphere only, in the specialised kernels.
    pub occluders: Occluders,
    /// Some sphere transmits: the layered backends trace a tree (docs/tree.md).
    pub glass: bool,
}

impl Plan {
    /// The plan of `scene` as it will be rendered (its tolerance and bounces applied).
    pub fn of(scene: &GpuScene) -> Plan {
        let cut = scene.cut();
        Plan {
            features: Features::of(scene, cut.layers),
            cut,
            tolerance: scene.tolerance,
            lights: scene.lights.len(),
            specular_spheres: scene.spheres.iter().filter(|s| s.specular > 0.0).count(),
            layout: None,
            compact: None,
            pipeline: "split".into(),
            precision: match scene.params.test_precision {
                strata_kernels::PRECISION_F64 => "f64 (sphere test)".into(),
                _ => "f32".into(),
            },
            accumulate: "stack".into(),
            intersect: match scene.params.intersect {
                strata_kernels::INTERSECT_TEXTBOOK => "textbook".into(),
                _ => "robust".into(),
            },
            specialise: scene.specialise,
            occluders: (*scene.occluders()).clone(),
            glass: scene.glass(),
        }
    }

    /// One line of how the cut-off went: what `strata render` prints.
    pub fn cut_summary(&self) -> String {
        let c = &self.cut;
        let layers = self.layers_summary();
        if c.prune == 0.0 {
            return layers;
        }
        format!(
            "{}; the tree's branches of path weight <= {:.3e} cut (together they change a \
             channel by less than {:.3e}; bound in all {:.3e})",
            layers.replace(" (exact)", ""),
            c.prune,
            c.branch_bound,
            c.bound
        )
    }

    fn layers_summary(&self) -> String {
        let c = &self.cut;
        let bound = c.depth_bound;
        if c.layers < c.max_layers && bound == 0.0 {
            format!(
                "{} of {} traced (exact: the deeper layers weigh 0)",
                c.layers,
                crate::words::plural(c.max_layers as usize, "layer")
            )
        } else if c.layers < c.max_layers {
            format!(
                "{} of {} traced (tolerance {:.3e}: deeper layers change a channel by at most {:.3e})",
                c.layers,
                crate::words::plural(c.max_layers as usize, "layer"),
                self.tolerance,
                bound
            )
        } else {
            match c.max_layers {
                1 => "the 1 layer traced (exact)".to_string(),
                n => format!("all {n} layers traced (exact)"),
            }
        }
    }
}

impl Plan {
    /// The `plan occluders` value: which lights' shadow rays test the hit's own sphere
    /// only.
    fn occluders_line(&self) -> String {
        let own = self.occluders.own_only_count();
        let uses = match self.specialise {
            true => "",
            false => ", unused: --specialise off",
        };
        match &self.occluders {
            Occluders::TooManySpheres(n) => format!(
                "all spheres (not proved: too many spheres, {n} > {})",
                occluders::MAX_SPHERES
            ),
            Occluders::Proved(lights) if own == 0 => format!(
                "all spheres (no light proved clear of every other sphere, of {})",
                count(lights.len(), "light")
            ),
            Occluders::Proved(lights) => {
                let which: Vec<String> = (0..lights.len())
                    .filter(|&k| lights[k])
                    .map(|k| k.to_string())
                    .collect();
                format!(
                    "own sphere only for {} of {} ({} {}: no other sphere within margin{uses})",
                    own,
                    count(lights.len(), "light"),
                    if own == 1 { "light" } else { "lights" },
                    which.join(", ")
                )
            }
        }
    }
}

fn count(n: usize, what: &str) -> String {
    match n {
        1 => format!("1 {what}"),
        n => format!("{n} {what}s"),
    }
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

impl fmt::Display for Plan {
    /// The plan as `key value` lines, the keys padded as `strata info` pads its own.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let k = &self.features;
        let c = &self.cut;
        let mut line = |key: &str, val: String| writeln!(f, "{:<20}{val}", format!("plan {key}"));
        line(
            "shadows",
            match k.shadows {
                true => format!("yes (shadow stage, {})", count(self.lights, "light")),
                false => "no (no lights: no shadow stage)".into(),
            },
        )?;
        line(
            "specular",
            match (k.specular, k.shadows) {
                (true, _) => format!(
                    "yes ({} with specular > 0)",
                    count(self.specular_spheres, "sphere")
                ),
                (false, true) => "no (no sphere with specular > 0: no highlight term)".into(),
                (false, false) => "no (no lights: no highlight term)".into(),
            },
        )?;
        if k.shadows {
            line("occluders", self.occluders_line())?;
        }
        line(
            "reflect",
            match k.reflect {
                true => "yes (reflect stage)".into(),
                false if c.alpha_max == 0.0 => "no (every alpha 0: one layer)".into(),
                false => "no (one layer)".into(),
            },
        )?;
        line(
            "layers",
            format!(
                "{} of {} ({} max {:.4}, radiance bound {:.4})",
                c.layers,
                c.max_layers,
                if self.glass { "alpha + kt" } else { "alpha" },
                c.alpha_max,
                c.radiance_max
            ),
        )?;
        if self.glass {
            line(
                "tree",
                format!(
                    "yes: at most 2^d rays a pixel at depth d ({:.0} at the deepest of {}); \
                     branches of path weight <= {:.3e} cut",
                    2f64.powi(c.layers as i32 - 1),
                    count(c.layers as usize, "depth"),
                    c.prune
                ),
            )?;
        }
        line(
            "bound",
            if c.prune > 0.0 {
                format!(
                    "{:.3e} (the tree's cut branches {:.3e}, the layers left out {:.3e})",
                    c.bound, c.branch_bound, c.depth_bound
                )
            } else if c.layers < c.max_layers && c.bound == 0.0 {
                "0 (exact: the deeper layers weigh 0)".into()
            } else if c.layers < c.max_layers {
                format!(
                    "{:.3e} (alpha_max^{} x radiance bound < tolerance {:.3e})",
                    c.bound, c.layers, self.tolerance
                )
            } else if self.tolerance > 0.0 {
                format!(
                    "0 (exact: every layer can still move a channel by {:.3e} or more)",
                    self.tolerance
                )
            } else {
                "0 (exact: tolerance 0)".into()
            },
        )?;
        line(
            "kernels",
            match self.specialise {
                true => format!(
                    "specialised (shadows {}, specular {}, reflect {})",
                    yes(k.shadows),
                    yes(k.specular),
                    yes(k.reflect)
                ),
                false => "general (--specialise off)".into(),
            },
        )?;
        if let Some(layout) = &self.layout {
            line("layout", layout.clone())?;
        }
        line("pipeline", self.pipeline.clone())?;
        line("intersect", self.intersect.clone())?;
        line("precision", self.precision.clone())?;
        line("accumulate", self.accumulate.clone())?;
        if let Some(compact) = &self.compact {
            line("compact", compact.clone())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Camera, Light as SceneLight, Scene, Sphere as SceneSphere};
    use glam::DVec3;

    fn scene(alpha: f64, specular: f64, lights: usize, bounces: u32) -> GpuScene {
        let s = Scene {
            width: 4,
            height: 4,
            camera: Camera {
                position: DVec3::new(0.0, 0.0, -5.0),
                look_at: DVec3::ZERO,
                up: DVec3::Y,
                fov_y_deg: 40.0,
            },
            max_bounces: bounces,
            background: DVec3::ZERO,
            ambient: DVec3::splat(0.5),
            lights: (0..lights)
                .map(|_| SceneLight {
                    position: DVec3::new(0.0, 5.0, -5.0),
                    color: DVec3::splat(0.25),
                })
                .collect(),
            spheres: vec![SceneSphere {
                center: DVec3::ZERO,
                radius: 1.0,
                color: DVec3::splat(1.0),
                alpha,
                specular,
                shininess: 32.0,
                transmission: 0.0,
                ior: crate::scene::DEFAULT_IOR,
            }],
        };
        GpuScene::new(&s, bounces)
    }

    #[test]
    fn cut_is_the_first_layer_count_below_the_tolerance() {
        // R = 1 * 0.5 + (1 + 1) * 0.25 = 1; 0.5^6 = 0.0156 > 0.01 > 0.5^7 = 0.0078.
        let g = scene(0.5, 1.0, 1, 20);
        let c = Cut::of(&g, 0.01);
        assert_eq!(c.radiance_max, 1.0);
        assert_eq!((c.layers, c.max_layers), (7, 21));
        assert_eq!(c.bound, 0.5f64.powi(7));
        // Tolerance 0: every layer; a perfect mirror is never cut.
        assert_eq!(Cut::of(&g, 0.0).layers, 21);
        assert_eq!((Cut::of(&g, 0.0).bound), 0.0);
        assert_eq!(Cut::of(&scene(1.0, 1.0, 1, 20), 0.01).layers, 21);
        // Never beyond max_bounces: a cut that would come later is no cut.
        let short = Cut::of(&scene(0.5, 1.0, 1, 3), 0.01);
        assert_eq!((short.layers, short.bound), (4, 0.0));
        // Every alpha 0: one layer, exact even at tolerance 0.
        let matte = Cut::of(&scene(0.0, 1.0, 1, 5), 0.0);
        assert_eq!((matte.layers, matte.bound), (1, 0.0));
        // Tolerance 0 deep enough that alpha^L underflows f64: still every layer.
        let deep = Cut::of(&scene(0.3, 1.0, 1, 1024), 0.0);
        assert_eq!(0.3f64.powi(1000), 0.0);
        assert_eq!(deep.layers, 1025);
    }

    /// The scene's kept cut follows every input but an in-place edit of its spheres, and a
    /// clone (whose spheres may then be edited) makes its own.
    #[test]
    fn the_kept_cut_follows_the_scene() {
        let mut g = scene(0.5, 1.0, 1, 20);
        assert_eq!(g.cut(), Cut::of(&g, 0.0));
        g.tolerance = 0.01;
        assert_eq!(g.cut().layers, 7);
        g.bounces = 3;
        assert_eq!(g.cut().layers, 4);
        g.lights[0].color = [0.0; 3];
        g.params.ambient = [0.0; 3];
        assert_eq!(g.cut(), Cut::of(&g, 0.01));
        assert_eq!(g.cut().radiance_max, 0.0);
        let mut matte = g.clone();
        matte.params.ambient = [0.5; 3];
        matte.spheres[0].alpha = 0.0;
        matte.spheres[0].specular = 0.0;
        assert_eq!(matte.cut().layers, 1);
        assert!(g.any_specular() && !matte.any_specular());
        assert_eq!(
            g.cut().layers,
            1,
            "radiance 0: the first layer is the image"
        );
    }

    #[test]
    fn features_follow_the_scene() {
        let f = Plan::of(&scene(0.5, 1.0, 1, 2)).features;
        assert_eq!(f, Features::ALL);
        let f = Plan::of(&scene(0.5, 0.0, 1, 2)).features;
        assert!(f.shadows && !f.specular && f.reflect);
        // Without lights a specular sphere has no highlight.
        let f = Plan::of(&scene(0.0, 1.0, 0, 2)).features;
        assert!(!f.shadows && !f.specular && !f.reflect);
        let mut general = scene(0.0, 0.0, 0, 2);
        general.specialise = false;
        assert_eq!(general.features(), Features::ALL);
    }

    #[test]
    fn occluders_line_names_the_proved_lights() {
        // One sphere, two lights outside it: nothing else can block either.
        let mut g = scene(0.5, 1.0, 2, 2);
        let own = "plan occluders      own sphere only for 2 of 2 lights (lights 0, 1:";
        assert!(Plan::of(&g).to_string().contains(own), "{}", Plan::of(&g));
        assert!(g
            .kernel_lights()
            .iter()
            .all(|l| l.occluders == strata_kernels::OCCLUDERS_OWN));
        // The general kernels keep scanning: the proof is printed, marked unused.
        g.specialise = false;
        assert!(Plan::of(&g)
            .to_string()
            .contains("unused: --specialise off"));
        assert!(g
            .kernel_lights()
            .iter()
            .all(|l| l.occluders == strata_kernels::OCCLUDERS_ALL));
        // No lights: no line.
        assert!(!Plan::of(&scene(0.5, 1.0, 0, 2))
            .to_string()
            .contains("occluders"));
    }

    /// Glass: half the tolerance on the depth (with alpha + kt the children's weight),
    /// half on the branches, the prune (T / 2) / (2^L R); no prune at tolerance 0; a
    /// finite bound however deep the tree.
    #[test]
    fn a_tree_spends_half_the_tolerance_on_its_branches() {
        let glass = |bounces: u32| {
            let mut g = scene(0.1, 0.0, 1, bounces);
            g.spheres[0].transmission = 0.8;
            g
        };
        let g = glass(4);
        let c = Cut::of(&g, 0.01);
        assert_eq!(c.alpha_max, 0.1f32 as f64 + 0.8f32 as f64);
        assert_eq!(c.layers, 5, "0.9^L R never falls under 0.005 by 5 layers");
        assert_eq!(c.prune, 0.005 / (32.0 * c.radiance_max));
        assert_eq!(c.bound, 0.005);
        assert_eq!(Cut::of(&g, 0.0).prune, 0.0);
        assert_eq!(Cut::of(&g, 0.0).bound, 0.0);
        let deep = Cut::of(&glass(2000), 0.01);
        assert!(deep.bound.is_finite() && deep.prune >= 0.0, "{deep:?}");
        assert!(Plan::of(&g.with_tolerance(0.01))
            .cut_summary()
            .contains("the tree's branches"));
        // The chain is cut as before: no prune.
        assert_eq!(Cut::of(&scene(0.5, 1.0, 1, 20), 0.01).prune, 0.0);
    }
}
