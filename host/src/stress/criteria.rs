//! What a stress scene must meet against the f64 reference, and how each figure is
//! measured. A scene file declares its criteria and known limits in comment lines
//! (`# criterion: within1 >= 0.99`, `# limit: wgpu robust within1: reason`).

use std::fmt;

use strata_kernels::intersect::SphereTest;
use strata_kernels::{camera, intersect, shadows, NO_HIT};

use crate::image_io::Image;
use crate::reference::recursive;
use crate::scene::gpu::GpuScene;
use crate::scene::{CameraBasis, Scene};

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Measure {
    /// Channels that are NaN or infinite (count, at most the threshold).
    NanInf,
    /// Fraction of pixels whose primary ray hits the same sphere (or nothing) as the
    /// reference's (at least the threshold). Needs the backend's hit ids: the CPU stage
    /// path only.
    HitMask,
    /// Fraction of the pixels whose primary ray hits the same sphere as the reference's
    /// where some light is shadowed although the reference sees it lit (at most).
    Acne,
    /// Fraction of pixels with every channel within 1/255 of the reference, both clamped
    /// to [0, 1] as the 8-bit image is (at least).
    Within1,
    /// Chaotic scenes: the fraction of pixels beyond 1/255 of the reference, at most the
    /// threshold times that of the reference rendered with the camera moved by one f32
    /// ulp, plus 0.01.
    Chaos,
}

impl Measure {
    pub const ALL: [Measure; 5] = [
        Measure::NanInf,
        Measure::HitMask,
        Measure::Acne,
        Measure::Within1,
        Measure::Chaos,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Measure::NanInf => "nan",
            Measure::HitMask => "hitmask",
            Measure::Acne => "acne",
            Measure::Within1 => "within1",
            Measure::Chaos => "chaos",
        }
    }
    /// Whether a larger figure is better (the threshold is a minimum).
    pub fn at_least(self) -> bool {
        matches!(self, Measure::HitMask | Measure::Within1)
    }
    fn parse(s: &str) -> Option<Measure> {
        Measure::ALL.into_iter().find(|m| m.name() == s)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Criterion {
    pub measure: Measure,
    pub threshold: f64,
}

impl Criterion {
    pub fn new(measure: Measure, threshold: f64) -> Criterion {
        Criterion { measure, threshold }
    }
    /// Whether `figure` meets the criterion (`threshold` as computed for this run: the
    /// chaos criterion's depends on the reference).
    pub fn holds(&self, figure: f64, threshold: f64) -> bool {
        if self.measure.at_least() {
            figure >= threshold
        } else {
            figure <= threshold
        }
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let op = if self.measure.at_least() { ">=" } else { "<=" };
        write!(f, "{} {op} {}", self.measure.name(), self.threshold)
    }
}

/// A criterion a backend (or `*`) in a precision (the resolved `--precision`, f32 or
/// f64, or `*`) with an intersect formulation (or `*`) is known not to meet today, and
/// why.
#[derive(Clone, Debug, PartialEq)]
pub struct Limit {
    pub backend: String,
    pub precision: String,
    pub intersect: String,
    pub measure: Measure,
    pub reason: String,
}

impl Limit {
    pub fn applies(
        &self,
        backend: &str,
        precision: &str,
        intersect: &str,
        measure: Measure,
    ) -> bool {
        (self.backend == "*" || self.backend == backend)
            && (self.precision == "*" || self.precision == precision)
            && (self.intersect == "*" || self.intersect == intersect)
            && self.measure == measure
    }
}

impl fmt::Display for Limit {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "{} {} {} {}: {}",
            self.backend,
            self.precision,
            self.intersect,
            self.measure.name(),
            self.reason
        )
    }
}

/// The criteria and limits a scene file declares in its comments.
pub fn parse_header(text: &str) -> Result<(Vec<Criterion>, Vec<Limit>), String> {
    let mut criteria = Vec::new();
    let mut limits = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let bad = |what: &str| format!("line {}: {what}: {line:?}", n + 1);
        if let Some(rest) = line.strip_prefix("# criterion:") {
            let words: Vec<&str> = rest.split_whitespace().collect();
            let [m, op, t] = words[..] else {
                return Err(bad("expected `# criterion: MEASURE OP THRESHOLD`"));
            };
            let measure = Measure::parse(m).ok_or_else(|| bad("unknown measure"))?;
            let want = if measure.at_least() { ">=" } else { "<=" };
            if op != want {
                return Err(bad(&format!("{m} takes {want}")));
            }
            let threshold = t.parse().map_err(|_| bad("threshold is not a number"))?;
            criteria.push(Criterion { measure, threshold });
        } else if let Some(rest) = line.strip_prefix("# limit:") {
            let (head, reason) = rest.split_once(':').ok_or_else(|| bad("no reason"))?;
            let words: Vec<&str> = head.split_whitespace().collect();
            // The three-word form (from before --precision) holds in either precision.
            let (b, p, i, m) = match words[..] {
                [b, p, i, m] => (b, p, i, m),
                [b, i, m] => (b, "*", i, m),
                _ => {
                    return Err(bad(
                        "expected `# limit: BACKEND PRECISION INTERSECT MEASURE: reason`",
                    ))
                }
            };
            if !["*", "f32", "f64"].contains(&p) {
                return Err(bad("precision is f32, f64 or *"));
            }
            let measure = Measure::parse(m).ok_or_else(|| bad("unknown measure"))?;
            limits.push(Limit {
                backend: b.into(),
                precision: p.into(),
                intersect: i.into(),
                measure,
                reason: reason.trim().into(),
            });
        }
    }
    Ok((criteria, limits))
}

/// The reference's view of the primary hits: per pixel the sphere hit (or `NO_HIT`) and
/// per light whether it is seen from that hit.
pub struct PrimaryHits {
    pub sphere: Vec<u32>,
    /// `lights` bits per pixel, row-major.
    pub visible: Vec<bool>,
    pub lights: usize,
}

/// Primary hits of the f64 reference (recursive.rs's own intersection and shadow test).
pub fn reference_hits(scene: &Scene) -> PrimaryHits {
    let cam = CameraBasis::new(scene);
    let lights = scene.lights.len();
    let mut out = PrimaryHits {
        sphere: Vec::with_capacity(scene.pixels()),
        visible: Vec::with_capacity(scene.pixels() * lights),
        lights,
    };
    for py in 0..scene.height {
        for px in 0..scene.width {
            let ray = recursive::primary_ray(&cam, px, py);
            match recursive::closest_hit(&ray, &scene.spheres) {
                Some(hit) => {
                    out.sphere.push(hit.sphere as u32);
                    let from = recursive::offset_origin(hit.point, hit.normal);
                    for l in &scene.lights {
                        out.visible.push(recursive::light_visible(
                            from,
                            l.position,
                            &scene.spheres,
                        ));
                    }
                }
                None => {
                    out.sphere.push(NO_HIT);
                    out.visible.extend(std::iter::repeat_n(false, lights));
                }
            }
        }
    }
    out
}

/// Primary hits of the f32 stage functions, as the CPU backend computes them (camera,
/// intersect and shadows stages with the scene's `Params::intersect`).
pub fn stage_hits(gpu: &GpuScene) -> PrimaryHits {
    let p = &gpu.params;
    let lights = gpu.lights.len();
    let mut out = PrimaryHits {
        sphere: Vec::new(),
        visible: Vec::new(),
        lights,
    };
    for py in 0..p.height {
        for px in 0..p.width {
            let ray = camera::primary_ray(p, px, py);
            let hit = intersect::closest_hit_by(SphereTest::of(p), &ray, &gpu.spheres);
            out.sphere.push(hit.sphere);
            let mask: Vec<u32> = gpu
                .lights
                .chunks(32)
                .map(|c| shadows::visibility_word_by(SphereTest::of(p), &hit, &gpu.spheres, c))
                .collect();
            out.visible
                .extend((0..lights).map(|k| shadows::is_visible(&mask, k)));
        }
    }
    out
}

/// Fraction of pixels whose primary hit agrees.
pub fn hit_mask_agreement(a: &PrimaryHits, reference: &PrimaryHits) -> f64 {
    let same = a
        .sphere
        .iter()
        .zip(&reference.sphere)
        .filter(|(x, y)| x == y)
        .count();
    same as f64 / reference.sphere.len().max(1) as f64
}

/// Of the pixels that hit the same sphere as the reference, the fraction where a light
/// the reference sees is shadowed (0 when there are none).
pub fn acne(a: &PrimaryHits, reference: &PrimaryHits) -> f64 {
    let n = reference.lights;
    let (mut both, mut acne) = (0usize, 0usize);
    for (i, (x, y)) in a.sphere.iter().zip(&reference.sphere).enumerate() {
        if x != y || *x == NO_HIT {
            continue;
        }
        both += 1;
        let range = i * n..(i + 1) * n;
        if a.visible[range.clone()]
            .iter()
            .zip(&reference.visible[range])
            .any(|(mine, theirs)| *theirs && !*mine)
        {
            acne += 1;
        }
    }
    if both == 0 {
        0.0
    } else {
        acne as f64 / both as f64
    }
}

/// Channels that are NaN or infinite.
pub fn non_finite(image: &Image) -> usize {
    image
        .pixels
        .iter()
        .flatten()
        .filter(|c| !c.is_finite())
        .count()
}

/// Fraction of pixels whose clamped channels are all within 1/255 of the reference's.
/// A non-finite channel is never within.
pub fn within_1(image: &Image, reference: &Image) -> f64 {
    let c = |v: f32| v.clamp(0.0, 1.0);
    let close = image
        .pixels
        .iter()
        .zip(&reference.pixels)
        .filter(|(a, b)| {
            a.iter()
                .zip(b.iter())
                .all(|(x, y)| x.is_finite() && (c(*x) - c(*y)).abs() <= 1.0 / 255.0 + 1e-6)
        })
        .count();
    close as f64 / reference.pixels.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hits(sphere: &[u32], visible: &[bool]) -> PrimaryHits {
        PrimaryHits {
            sphere: sphere.to_vec(),
            visible: visible.to_vec(),
            lights: 1,
        }
    }

    #[test]
    fn hit_mask_and_acne_count_what_they_say() {
        let reference = hits(&[0, 0, 1, NO_HIT], &[true, true, false, false]);
        // Pixel 1 shadowed where the reference is lit (acne), pixel 2 hits another sphere.
        let mine = hits(&[0, 0, 0, NO_HIT], &[true, false, true, false]);
        assert_eq!(hit_mask_agreement(&mine, &reference), 0.75);
        // Two pixels hit the same sphere, one of them is acne; lit where the reference is
        // shadowed (pixel 2) is not acne, and it hits another sphere anyway.
        assert_eq!(acne(&mine, &reference), 0.5);
        assert_eq!(acne(&reference, &reference), 0.0);
    }

    #[test]
    fn within_1_clamps_and_rejects_non_finite() {
        let mut a = Image::new(4, 1);
        let mut b = Image::new(4, 1);
        a.pixels = vec![
            [0.0; 3],
            [2.0, 0.0, 0.0],
            [f32::NAN, 0.0, 0.0],
            [0.5, 0.0, 0.0],
        ];
        b.pixels = vec![
            [0.5 / 255.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0; 3],
            [0.5 + 2.0 / 255.0, 0.0, 0.0],
        ];
        assert_eq!(within_1(&a, &b), 0.5);
        assert_eq!(non_finite(&a), 1);
    }

    #[test]
    fn header_round_trips_and_rejects_mistakes() {
        let c = vec![
            Criterion::new(Measure::Within1, 0.99),
            Criterion::new(Measure::Acne, 0.001),
        ];
        let l = vec![Limit {
            backend: "*".into(),
            precision: "f32".into(),
            intersect: "textbook".into(),
            measure: Measure::Within1,
            reason: "why: with a colon".into(),
        }];
        let text: String = c
            .iter()
            .map(|c| format!("# criterion: {c}\n"))
            .chain(l.iter().map(|l| format!("# limit: {l}\n")))
            .collect();
        assert_eq!(parse_header(&text).unwrap(), (c, l));
        assert!(parse_header("# criterion: within1 <= 0.99").is_err());
        assert!(parse_header("# criterion: within1 >= x").is_err());
        assert!(parse_header("# limit: cpu robust within1").is_err());
        assert!(parse_header("# limit: cpu f16 robust within1: why").is_err());
        // The three-word form holds in either precision.
        let (_, old) = parse_header("# limit: cpu robust within1: why").unwrap();
        assert_eq!(old[0].precision, "*");
    }

    #[test]
    fn limit_applies_to_its_backend_precision_formulation_and_measure() {
        let l = Limit {
            backend: "wgpu".into(),
            precision: "f32".into(),
            intersect: "*".into(),
            measure: Measure::Acne,
            reason: String::new(),
        };
        assert!(l.applies("wgpu", "f32", "robust", Measure::Acne));
        assert!(l.applies("wgpu", "f32", "textbook", Measure::Acne));
        assert!(!l.applies("wgpu", "f64", "robust", Measure::Acne));
        assert!(!l.applies("cpu", "f32", "robust", Measure::Acne));
        assert!(!l.applies("wgpu", "f32", "robust", Measure::Within1));
    }
}
