//! The f64 reference's own sensitivity, the yardstick for chaotic scenes: in a chain of
//! mirrors (the sphereflake's tangent spheres, the stress suite's four_mirrors) any
//! perturbation of the rays' input, f32 rounding or an f64 camera moved by that much,
//! changes some pixels by more than 1/255. An f32 render is then judged against what
//! such a perturbation does to the f64 image itself, so chaos is not called error. The
//! stress suite's `chaos` criterion (one camera move of one ulp) and `strata check`'s
//! conditioned criterion ([`Sensitivity`], [`judge`]) both measure it here.

use glam::DVec3;
use rayon::prelude::*;

use crate::image_io::Image;
use crate::metrics::{self, MetricsError};
use crate::reference::recursive;
use crate::scene::Scene;

/// `scene` with the camera moved by `ulps` f32 ulps (of max(|x|, 1)) in each coordinate,
/// towards `corner` (each component +1 or -1).
pub fn camera_moved(scene: &Scene, ulps: f64, corner: [f64; 3]) -> Scene {
    let mut moved = scene.clone();
    let ulp = |x: f64| ulps * x.abs().max(1.0) * f32::EPSILON as f64;
    let p = moved.camera.position;
    moved.camera.position = p + DVec3::new(
        corner[0] * ulp(p.x),
        corner[1] * ulp(p.y),
        corner[2] * ulp(p.z),
    );
    moved
}

/// `scene` with the camera moved by one f32 ulp in each coordinate: the perturbation that
/// rounding the scene to f32 makes.
pub fn camera_moved_one_ulp(scene: &Scene) -> Scene {
    camera_moved(scene, 1.0, [1.0; 3])
}

/// The f64 reference of `scene` with the camera moved one f32 ulp.
pub fn perturbed_reference(scene: &Scene, bounces: u32) -> Image {
    recursive::render(&camera_moved_one_ulp(scene), bounces)
}

/// The eight corners of the box the camera is moved to.
pub const CORNERS: [[f64; 3]; 8] = [
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
    [1.0, -1.0, 1.0],
    [-1.0, -1.0, 1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [1.0, -1.0, -1.0],
    [-1.0, -1.0, -1.0],
];

/// How far `strata check` moves the camera, in f32 ulps per coordinate. One ulp is a
/// single sample of the rounding, coherent over the image; the f32 pipeline rounds every
/// ray afresh at every bounce (the hit point, then the normal divided by a small radius),
/// so it reaches pixels that one such move leaves alone. Measured on the sphereflake
/// (docs/bvh.md): with the eight corners of a box of one ulp, a tenth of a percent of the
/// well-conditioned pixels still differ in the f32 image; of four ulps, none to 99.9%.
pub const CHECK_ULPS: f64 = 4.0;

/// Which pixels of the reference are ill-conditioned: those that some camera move (to a
/// corner of a box `ulps` f32 ulps wide) changes by more than 1/255 in some channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensitivity {
    pub ill: Vec<bool>,
    /// Fraction of the pixels that are ill-conditioned (beyond 1/255 in some move).
    pub fraction: f64,
    /// Fraction of the pixels beyond 1/255 in one move, on average over the moves: what
    /// one perturbation of the reference produces.
    pub one_move: f64,
}

impl Sensitivity {
    /// From the reference and its perturbed renders (at least one, each its size).
    pub fn new(reference: &Image, perturbed: &[Image]) -> Result<Sensitivity, MetricsError> {
        let mut ill = vec![false; reference.pixels.len()];
        let mut beyond = 0usize;
        for p in perturbed {
            for (i, w) in ill.iter_mut().zip(metrics::within_1_mask(p, reference)?) {
                *i |= !w;
                beyond += !w as usize;
            }
        }
        if perturbed.is_empty() || ill.is_empty() {
            return Err(MetricsError::Empty);
        }
        let n = ill.len() as f64;
        Ok(Sensitivity {
            fraction: ill.iter().filter(|&&i| i).count() as f64 / n,
            one_move: beyond as f64 / (n * perturbed.len() as f64),
            ill,
        })
    }

    /// The reference's sensitivity to the camera moved to each corner of a box `ulps`
    /// f32 ulps wide (eight reference renders, in parallel).
    pub fn of(
        scene: &Scene,
        bounces: u32,
        reference: &Image,
        ulps: f64,
    ) -> Result<Sensitivity, MetricsError> {
        let perturbed: Vec<Image> = CORNERS
            .par_iter()
            .map(|&c| recursive::render(&camera_moved(scene, ulps, c), bounces))
            .collect();
        Sensitivity::new(reference, &perturbed)
    }
}

/// The conditioned criterion: an image passes when at least `min_within` of the
/// well-conditioned pixels are within 1/255, the fraction of all pixels beyond 1/255 is at
/// most `factor` x [`Sensitivity::one_move`] plus `slack`, no pixel is NaN or infinite,
/// and at most `max_ill` of the pixels are ill-conditioned (beyond that the scene is too
/// chaotic for the yardstick to say anything).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rule {
    pub min_within: f64,
    pub factor: f64,
    pub slack: f64,
    pub max_ill: f64,
}

impl Rule {
    /// `strata check`'s rule with its `--min-within`: the image may be beyond 1/255 at no
    /// more pixels than one perturbation of the reference is, plus check's own 0.1%.
    /// (The union of the moves marks about twice one move's pixels, so this is not
    /// implied by the well-conditioned pixels' agreement.)
    pub fn check(min_within: f64) -> Rule {
        Rule {
            min_within,
            factor: 1.0,
            slack: 0.001,
            max_ill: 0.05,
        }
    }

    /// The fraction of pixels beyond 1/255 that `sensitivity` allows.
    pub fn allowed_beyond(&self, sensitivity: &Sensitivity) -> f64 {
        self.factor * sensitivity.one_move + self.slack
    }
}

/// One image against the reference (or another image of the same scene), judged by the
/// conditioned criterion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Judgement {
    /// Fraction of all pixels within 1/255.
    pub within: f64,
    /// Fraction of the well-conditioned pixels within 1/255 (1 when there are none).
    pub well_within: f64,
    /// Fraction of all pixels beyond 1/255 (1 - `within`).
    pub beyond: f64,
    /// The most `beyond` may be.
    pub allowed_beyond: f64,
    /// The reference's own sensitivity: fraction of ill-conditioned pixels.
    pub ill: f64,
    /// Pixels with a NaN or infinite channel in either image.
    pub non_finite: usize,
    /// Whether the conditioned criterion holds.
    pub passes: bool,
}

/// `image` against `against` under `rule`, the pixels classified by `sensitivity`.
pub fn judge(
    image: &Image,
    against: &Image,
    sensitivity: &Sensitivity,
    rule: &Rule,
) -> Result<Judgement, MetricsError> {
    let within = metrics::within_1_mask(image, against)?;
    if within.len() != sensitivity.ill.len() {
        return Err(MetricsError::SizeMismatch {
            a: (image.width, image.height),
            b: (against.width, against.height),
        });
    }
    let n = within.len();
    let close = within.iter().filter(|&&w| w).count();
    let (mut well, mut well_close) = (0usize, 0usize);
    for (&w, &ill) in within.iter().zip(&sensitivity.ill) {
        if !ill {
            well += 1;
            well_close += w as usize;
        }
    }
    let non_finite = image
        .pixels
        .iter()
        .zip(&against.pixels)
        .filter(|(a, b)| a.iter().chain(b.iter()).any(|c| !c.is_finite()))
        .count();
    let fraction = close as f64 / n as f64;
    let well_within = if well == 0 {
        1.0
    } else {
        well_close as f64 / well as f64
    };
    let beyond = 1.0 - fraction;
    let allowed_beyond = rule.allowed_beyond(sensitivity);
    Ok(Judgement {
        within: fraction,
        well_within,
        beyond,
        allowed_beyond,
        ill: sensitivity.fraction,
        non_finite,
        passes: non_finite == 0
            && sensitivity.fraction <= rule.max_ill
            && well_within >= rule.min_within
            && beyond <= allowed_beyond,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(values: &[f32]) -> Image {
        let mut im = Image::new(values.len() as u32, 1);
        im.pixels = values.iter().map(|&v| [v, 0.0, 0.0]).collect();
        im
    }

    /// 1000 pixels, of which those in `moved` are off by 0.5.
    fn off_at(moved: &[usize]) -> Image {
        let mut v = vec![0.5f32; 1000];
        for &i in moved {
            v[i] = 0.0;
        }
        image(&v)
    }

    #[test]
    fn chaos_where_the_reference_itself_moves_passes() {
        let reference = off_at(&[]);
        let s = Sensitivity::new(&reference, &[off_at(&[1, 2, 3]), off_at(&[1, 2, 3])]).unwrap();
        assert_eq!((s.fraction, s.one_move), (0.003, 0.003));
        let rule = Rule::check(0.999);
        // Off at 4 pixels, 3 of them ill-conditioned: 99.6% within, below 99.9%, and one
        // well-conditioned pixel of 997 off is below 99.9% too.
        let j = judge(&off_at(&[1, 2, 3, 500]), &reference, &s, &rule).unwrap();
        assert_eq!(j.within, 0.996);
        assert_eq!(j.well_within, 996.0 / 997.0);
        assert!((j.allowed_beyond - 0.004).abs() < 1e-12);
        assert!(!j.passes, "{j:?}");
        let j = judge(&off_at(&[1, 2, 3]), &reference, &s, &rule).unwrap();
        assert!(j.passes && j.well_within == 1.0, "{j:?}");
    }

    #[test]
    fn more_beyond_than_one_move_makes_fails() {
        let reference = off_at(&[]);
        // Two moves of 2 pixels each: 4 ill pixels, 0.2% in one move, 0.3% allowed.
        let s = Sensitivity::new(&reference, &[off_at(&[1, 2]), off_at(&[3, 4])]).unwrap();
        assert_eq!((s.fraction, s.one_move), (0.004, 0.002));
        let rule = Rule::check(0.999);
        assert!(
            judge(&off_at(&[1, 3]), &reference, &s, &rule)
                .unwrap()
                .passes
        );
        // Every ill pixel off: the well-conditioned ones all agree, but that is more than
        // one perturbation of the reference makes.
        let all = judge(&off_at(&[1, 2, 3, 4]), &reference, &s, &rule).unwrap();
        assert_eq!(all.well_within, 1.0);
        assert!(all.beyond > all.allowed_beyond && !all.passes, "{all:?}");
    }

    #[test]
    fn too_chaotic_or_non_finite_never_passes() {
        let reference = off_at(&[]);
        let ill: Vec<usize> = (0..60).collect();
        let s = Sensitivity::new(&reference, &[off_at(&ill)]).unwrap();
        let j = judge(&reference, &reference, &s, &Rule::check(0.999)).unwrap();
        assert!(
            !j.passes,
            "6% ill-conditioned is beyond the rule's 5%: {j:?}"
        );
        let s = Sensitivity::new(&reference, std::slice::from_ref(&reference)).unwrap();
        let mut nan = off_at(&[]);
        nan.pixels[7][1] = f32::NAN;
        let j = judge(&nan, &reference, &s, &Rule::check(0.0)).unwrap();
        assert!(j.non_finite == 1 && !j.passes, "{j:?}");
    }

    #[test]
    fn sizes_must_agree_and_a_move_is_needed() {
        let s = Sensitivity::new(&off_at(&[]), &[off_at(&[])]).unwrap();
        let small = image(&[0.5; 10]);
        assert!(judge(&small, &small, &s, &Rule::check(0.999)).is_err());
        assert!(Sensitivity::new(&small, &[off_at(&[])]).is_err());
        assert!(Sensitivity::new(&small, &[]).is_err());
    }

    #[test]
    fn the_camera_moves_by_ulps_of_each_coordinate_to_each_corner() {
        let scene = crate::scene::parse(&crate::scene::paper51::generate(), "paper51").unwrap();
        let a = scene.camera.position;
        for corner in CORNERS {
            let b = camera_moved(&scene, 4.0, corner).camera.position;
            for (k, (x, y)) in [(a.x, b.x), (a.y, b.y), (a.z, b.z)].into_iter().enumerate() {
                let d = (y - x) * corner[k];
                assert!(
                    d > 0.0 && d == 4.0 * x.abs().max(1.0) * f32::EPSILON as f64,
                    "{x} -> {y}"
                );
            }
        }
        let mut seen = CORNERS.to_vec();
        seen.dedup();
        assert_eq!(seen.len(), 8);
        assert_eq!(
            camera_moved_one_ulp(&scene),
            camera_moved(&scene, 1.0, [1.0; 3])
        );
    }
}
