//! The stress scenes, generated (`strata stress --generate DIR` writes them; the files in
//! scenes/stress are this module's output, checked by a test). Each case is a scene, what
//! it stresses, the criteria it must meet against the f64 reference, and the limits
//! measured where f32 cannot meet one today (docs/stability.md lists them).

use super::criteria::{Criterion, Limit, Measure};

/// One scene of the suite.
pub struct Case {
    pub name: String,
    pub stresses: String,
    pub scene: Build,
    pub criteria: Vec<Criterion>,
    pub limits: Vec<Limit>,
}

#[derive(Clone, Debug)]
pub struct SphereSpec {
    pub center: [f64; 3],
    pub radius: f64,
    pub color: [f64; 3],
    pub alpha: f64,
    pub specular: f64,
    /// Transmission and index of refraction (docs/spec.md "Transmission"); 0 and 1.5 for
    /// an opaque sphere, whose file leaves both out.
    pub transmission: f64,
    pub ior: f64,
}

/// A scene as the generator builds it, written out as TOML.
#[derive(Clone, Debug)]
pub struct Build {
    pub size: u32,
    pub position: [f64; 3],
    pub look_at: [f64; 3],
    pub up: [f64; 3],
    pub fov_y_deg: f64,
    pub bounces: u32,
    pub background: [f64; 3],
    pub lights: Vec<([f64; 3], [f64; 3])>,
    pub spheres: Vec<SphereSpec>,
}

fn sphere(center: [f64; 3], radius: f64, color: [f64; 3], alpha: f64) -> SphereSpec {
    SphereSpec {
        center,
        radius,
        color,
        alpha,
        specular: 0.0,
        transmission: 0.0,
        ior: 1.5,
    }
}

/// A clear glass sphere: alpha 0, transmission `kt`, index `ior`.
fn glass(center: [f64; 3], radius: f64, kt: f64, ior: f64) -> SphereSpec {
    SphereSpec {
        transmission: kt,
        ior,
        ..sphere(center, radius, [1.0, 1.0, 1.0], 0.0)
    }
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

impl Build {
    fn new(position: [f64; 3], look_at: [f64; 3], fov_y_deg: f64, bounces: u32) -> Build {
        Build {
            size: 64,
            position,
            look_at,
            up: [0.0, 1.0, 0.0],
            fov_y_deg,
            bounces,
            background: [0.2, 0.3, 0.5],
            lights: Vec::new(),
            spheres: Vec::new(),
        }
    }

    fn light(mut self, position: [f64; 3]) -> Build {
        self.lights.push((position, [0.9, 0.9, 0.9]));
        self
    }

    fn sphere(mut self, s: SphereSpec) -> Build {
        self.spheres.push(s);
        self
    }

    /// Every position scaled by `s` then moved by `t` (radii scaled by `s`).
    fn transformed(&self, s: f64, t: [f64; 3]) -> Build {
        let p = |v: [f64; 3]| add(scale(v, s), t);
        let mut b = self.clone();
        b.position = p(b.position);
        b.look_at = p(b.look_at);
        for l in &mut b.lights {
            l.0 = p(l.0);
        }
        for sp in &mut b.spheres {
            sp.center = p(sp.center);
            sp.radius *= s;
        }
        b
    }

    pub fn toml(&self) -> String {
        let v = |a: [f64; 3]| format!("[{:?}, {:?}, {:?}]", a[0], a[1], a[2]);
        let mut out = format!(
            "[image]\nwidth = {0}\nheight = {0}\n\n[camera]\nposition = {1}\nlook_at = {2}\nup = {3}\nfov_y_deg = {4:?}\n\n[render]\nmax_bounces = {5}\nbackground = {6}\n",
            self.size,
            v(self.position),
            v(self.look_at),
            v(self.up),
            self.fov_y_deg,
            self.bounces,
            v(self.background)
        );
        for (p, c) in &self.lights {
            out += &format!("\n[[light]]\nposition = {}\ncolor = {}\n", v(*p), v(*c));
        }
        for s in &self.spheres {
            out += &format!(
                "\n[[sphere]]\ncenter = {}\nradius = {:?}\ncolor = {}\nalpha = {:?}\n",
                v(s.center),
                s.radius,
                v(s.color),
                s.alpha
            );
            if s.specular != 0.0 {
                out += &format!("specular = {:?}\n", s.specular);
            }
            if s.transmission != 0.0 {
                out += &format!("transmission = {:?}\nior = {:?}\n", s.transmission, s.ior);
            }
        }
        out
    }
}

const RED: [f64; 3] = [0.8, 0.2, 0.2];
const GREEN: [f64; 3] = [0.2, 0.8, 0.3];
const BLUE: [f64; 3] = [0.2, 0.3, 0.9];
const GREY: [f64; 3] = [0.6, 0.6, 0.6];
const GOLD: [f64; 3] = [0.9, 0.7, 0.2];

/// The default criteria: no NaN/Inf, the primary hit mask, no acne, and `within1` of
/// the pixels within 1/255 of the reference.
fn standard(within1: f64) -> Vec<Criterion> {
    vec![
        Criterion::new(Measure::NanInf, 0.0),
        Criterion::new(Measure::HitMask, 0.999),
        Criterion::new(Measure::Acne, 0.001),
        Criterion::new(Measure::Within1, within1),
    ]
}

/// A small scene of a few spheres on a large one, the base of the scale and translation
/// sweeps.
fn base_scene() -> Build {
    Build::new([0.0, 1.5, -6.0], [0.0, 0.0, 0.0], 45.0, 3)
        .light([4.0, 6.0, -4.0])
        .light([-5.0, 3.0, -2.0])
        .sphere(SphereSpec {
            specular: 0.5,
            ..sphere([0.0, 0.0, 0.0], 1.0, RED, 0.5)
        })
        .sphere(sphere([1.6, -0.5, 0.3], 0.5, GREEN, 0.3))
        .sphere(sphere([-1.5, -0.3, 0.8], 0.7, BLUE, 0.0))
        .sphere(sphere([0.0, -51.0, 0.0], 50.0, GREY, 0.2))
}

/// Four mirrors touching as a tetrahedron (edge 2, radius 1), seen through the opening
/// between three of them: rays that enter bounce among all four.
fn four_mirrors() -> Build {
    let k = std::f64::consts::FRAC_1_SQRT_2;
    let eye = -4.0 / 3f64.sqrt();
    let mut b = Build::new([eye + 0.02, eye + 0.01, eye], [0.0, 0.0, 0.0], 20.0, 32).light([
        eye * 0.6,
        eye * 0.4,
        eye * 0.5,
    ]);
    let corners = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    for (i, c) in corners.into_iter().enumerate() {
        b = b.sphere(sphere(scale(c, k), 1.0, [RED, GREEN, BLUE, GOLD][i], 0.9));
    }
    b
}

fn limit(backend: &str, precision: &str, intersect: &str, measure: Measure, reason: &str) -> Limit {
    Limit {
        backend: backend.into(),
        precision: precision.into(),
        intersect: intersect.into(),
        measure,
        reason: reason.into(),
    }
}

/// Every case of the suite, in file order.
pub fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let mut case = |name: String, stresses: String, scene: Build, criteria, limits| {
        out.push(Case {
            name,
            stresses,
            scene,
            criteria,
            limits,
        })
    };

    // Small spheres far away: b^2 - c of the textbook form cancels as d^2 / r^2 grows.
    for d in [1e2, 2e3, 4.1e3, 1e5] {
        let fov = 2.0 * (2.0f64 / d).atan().to_degrees();
        let scene = Build::new([0.0, 0.0, 0.0], [0.0, 0.0, d], fov, 1)
            .light([d * 0.5, d * 0.5, 0.0])
            .sphere(sphere([0.0, 0.0, d], 1.0, RED, 0.3))
            .sphere(sphere([0.8, 0.8, d - 1.5], 0.3, GREEN, 0.0));
        case(
            format!("far_small_{d:e}"),
            format!(
                "spheres of radius 1 and 0.3 at distance {d:e} from the camera, filling the view"
            ),
            scene,
            standard(0.99),
            vec![],
        );
    }

    // The camera just above a huge sphere, the horizon in view.
    for r in [1e3, 1e5, 6.4e6] {
        let scene = Build::new([0.0, 1.0, 0.0], [0.0, 0.5, 20.0], 40.0, 2)
            .light([30.0, 40.0, 10.0])
            .sphere(sphere([0.0, -r, 0.0], r, GREY, 0.3))
            .sphere(sphere([0.0, 1.0, 8.0], 1.0, RED, 0.5))
            .sphere(sphere([-3.0, 0.5, 12.0], 0.5, BLUE, 0.0));
        case(
            format!("horizon_r{r:e}"),
            format!("camera 1 above a sphere of radius {r:e}, horizon in view, shadows on it"),
            scene,
            standard(0.99),
            vec![],
        );
    }

    // Huge spheres as walls, floor and ceiling with many bounces between them.
    for bounces in [16, 64, 256] {
        let r = 1e4;
        let mut scene = Build::new([0.0, 0.3, -1.5], [0.6, 0.1, 1.0], 60.0, bounces)
            .light([0.0, 1.5, 0.0])
            .sphere(sphere([0.5, -0.8, 1.0], 0.5, RED, 0.2));
        for (c, col) in [
            ([r + 2.0, 0.0, 0.0], GREY),
            ([-r - 2.0, 0.0, 0.0], GREEN),
            ([0.0, -r - 2.0, 0.0], BLUE),
            ([0.0, r + 2.0, 0.0], GOLD),
        ] {
            scene = scene.sphere(sphere(c, r, col, 0.9));
        }
        case(
            format!("walls_b{bounces}"),
            format!("spheres of radius 1e4 as walls, floor and ceiling 4 apart, {bounces} bounces"),
            scene,
            standard(0.99),
            vec![],
        );
    }

    // A scene scaled by 10^k, then translated far from the origin.
    for k in [-15, -9, -6, -3, -2, -1, 0, 1, 2, 3, 4, 6, 9, 15] {
        let s = 10f64.powi(k);
        case(
            format!("scaled_1e{k}"),
            format!("the base scene scaled by 1e{k}"),
            base_scene().transformed(s, [0.0; 3]),
            standard(0.99),
            vec![],
        );
    }
    for t in [1e3, 1e4, 2e4, 5e4, 1e5, 1e6] {
        case(
            format!("translated_{t:e}"),
            format!("the base scene moved by ({t:e}, {t:e}, {t:e})"),
            base_scene().transformed(1.0, [t, t, t]),
            standard(0.99),
            vec![],
        );
    }

    // Grazing light on a large sphere: shadow acne shows as shadowed pixels where the
    // reference is lit.
    for deg in [89.0, 89.5, 89.9] {
        let a = f64::to_radians(deg);
        let scene = Build::new([0.0, 3.0, -6.0], [0.0, 0.0, 0.0], 50.0, 1)
            .light([100.0 * a.sin(), 100.0 * a.cos(), 0.0])
            .sphere(sphere([0.0, -1000.0, 0.0], 1000.0, GREY, 0.2))
            .sphere(sphere([-1.0, 0.5, 1.0], 0.5, RED, 0.0));
        case(
            format!("grazing_{deg}"),
            format!(
                "light {deg} degrees from the normal at the view centre, a sphere of radius 1e3"
            ),
            scene,
            standard(0.99),
            vec![],
        );
    }

    // A tiny sphere resting on a huge one.
    for (small, big) in [(1e-3, 1e4), (1e-6, 1e6)] {
        let scene = Build::new([0.0, 2.0 * small, -6.0 * small], [0.0, small, 0.0], 40.0, 1)
            .light([0.0, 10.0 * small, -3.0 * small])
            .sphere(sphere([0.0, -big, 0.0], big, GREY, 0.3))
            .sphere(sphere([0.0, small, 0.0], small, RED, 0.3));
        case(
            format!("ratio_{small:e}_on_{big:e}"),
            format!("a sphere of radius {small:e} resting on one of radius {big:e}"),
            scene,
            standard(0.99),
            vec![],
        );
    }

    // Tangent spheres with a tiny gap, and a sphere nested in a shell of that gap.
    for gap in [1e-3, 1e-4, 4e-5] {
        let h = 1.0 + gap / 2.0;
        let scene = Build::new([0.0, 0.5, -5.0], [0.0, 0.0, 0.0], 40.0, 2)
            .light([2.0, 5.0, -4.0])
            .sphere(sphere([-h, 0.0, 0.0], 1.0, RED, 0.3))
            .sphere(sphere([h, 0.0, 0.0], 1.0, GREEN, 0.3))
            .sphere(sphere([0.0, 1.6, 0.5], 0.5, GOLD, 0.4))
            .sphere(sphere([0.0, 1.6, 0.5], 0.5 - gap, BLUE, 0.0));
        case(
            format!("gap_{gap:e}"),
            format!(
                "two spheres tangent but for a gap of {gap:e}; a shell {gap:e} thick over a sphere"
            ),
            scene,
            standard(0.99),
            vec![],
        );
    }

    // Camera inside a mirror sphere; camera exactly on a surface.
    let inside = Build::new([0.0, 0.0, 0.0], [0.0, -0.5, 1.0], 70.0, 8)
        .light([0.0, 2.0, 0.0])
        .sphere(sphere([0.0, 0.0, 0.0], 5.0, GREY, 0.8))
        .sphere(sphere([1.0, -1.0, 2.5], 0.8, RED, 0.2))
        .sphere(sphere([-1.5, -0.5, 2.0], 0.6, BLUE, 0.0));
    case(
        "inside_mirror".into(),
        "camera at the centre of a mirror sphere of radius 5 with two spheres and a light, 8 bounces"
            .into(),
        inside,
        standard(0.99),
        vec![],
    );
    let on_surface = Build::new([0.0, 0.0, -5.0], [1.0, 0.0, -5.0], 60.0, 2)
        .light([3.0, 3.0, -8.0])
        .sphere(sphere([0.0, 0.0, 0.0], 5.0, GREY, 0.5))
        .sphere(sphere([3.0, 0.0, -9.0], 1.0, RED, 0.0));
    case(
        "on_surface".into(),
        "camera exactly on a sphere of radius 5, looking along its tangent (half the rays enter it)"
            .into(),
        on_surface,
        standard(0.99),
        vec![],
    );

    // Rays passing a unit sphere's centre at r (1 +- j 2^-20), j up to k across the image:
    // the discriminant is near 0 in every pixel.
    for k in [1.0, 16.0, 256.0] {
        let dist: f64 = 4.0;
        let theta = (1.0 / dist).asin();
        let span = 2.0 * k * 2f64.powi(-20) / (dist * theta.cos());
        let scene = Build::new(
            [0.0, 0.0, -dist],
            [theta.sin(), 0.0, -dist + theta.cos()],
            span.to_degrees(),
            1,
        )
        .light([0.0, 5.0, -5.0])
        .sphere(sphere([0.0, 0.0, 0.0], 1.0, RED, 0.3));
        case(
            format!("limb_k{k}"),
            format!("rays passing at r (1 +- j 2^-20), |j| <= {k}, from a unit sphere's centre"),
            scene,
            standard(0.99),
            vec![],
        );
    }

    // Chaos: four touching mirrors, 32 bounces.
    case(
        "four_mirrors".into(),
        "four touching mirror spheres, 32 bounces: chaotic, so judged against f64 with the camera moved by one f32 ulp"
            .into(),
        four_mirrors(),
        vec![
            Criterion::new(Measure::NanInf, 0.0),
            Criterion::new(Measure::HitMask, 0.999),
            Criterion::new(Measure::Chaos, 2.0),
        ],
        vec![],
    );

    // Glass (the tree of reflected and transmitted rays): a checkered backdrop of matte
    // spheres seen through a glass sphere, at grazing incidence, with an index within
    // 1e-6 of vacuum's and one of 1e-3 (total internal reflection from outside), a deep
    // tree of an all-glass pair, and a glass sphere of radius 1e6 as a floor.
    let backdrop = |b: Build| {
        b.light([3.0, 6.0, -5.0])
            .sphere(sphere([-1.2, 0.0, 4.0], 1.0, RED, 0.0))
            .sphere(sphere([1.2, 0.0, 4.0], 1.0, GREEN, 0.0))
            .sphere(sphere([0.0, -51.5, 0.0], 50.0, GREY, 0.2))
    };
    // The view framed on the glass sphere's limb: rays meet it at up to 90 degrees.
    case(
        "glass_grazing".into(),
        "a glass sphere (ior 1.5) framed on its limb: refraction at grazing incidence".into(),
        backdrop(Build::new([0.98, 0.0, -4.0], [0.98, 0.0, 0.0], 6.0, 6)).sphere(glass(
            [0.0, 0.0, 0.0],
            1.0,
            0.95,
            1.5,
        )),
        standard(0.99),
        vec![],
    );
    for (label, ior) in [("1+1e-6", 1.0 + 1e-6), ("1e-3", 1e-3)] {
        case(
            format!("glass_ior_{label}"),
            format!("a glass sphere of ior {ior:e} before a backdrop"),
            backdrop(Build::new([0.0, 0.5, -5.0], [0.0, 0.0, 0.0], 40.0, 6)).sphere(glass(
                [0.0, 0.0, 0.0],
                1.0,
                0.95,
                ior,
            )),
            standard(0.99),
            vec![],
        );
    }
    case(
        "glass_deep_b15".into(),
        "two all-glass spheres (transmission 1), one inside the other, 15 bounces: a tree of 16 depths".into(),
        backdrop(Build::new([0.0, 0.4, -5.0], [0.0, 0.0, 0.0], 40.0, 15))
            .sphere(glass([0.0, 0.0, 0.0], 1.0, 1.0, 1.5))
            .sphere(glass([0.2, 0.1, 0.0], 0.45, 1.0, 1.0 / 1.5)),
        standard(0.99),
        vec![],
    );
    case(
        "glass_r1e6".into(),
        "a glass sphere of radius 1e6 as the floor under a lit sphere".into(),
        Build::new([0.0, 2.0, -6.0], [0.0, 0.0, 0.0], 45.0, 4)
            .light([3.0, 6.0, -5.0])
            .sphere(sphere([0.0, 1.0, 0.0], 1.0, RED, 0.3))
            .sphere(glass([0.0, -1e6, 0.0], 1e6, 0.9, 1.5))
            .sphere(sphere([0.0, -1e6 - 5.0, 0.0], 1.0, BLUE, 0.0)),
        standard(0.99),
        vec![],
    );

    // Underflow, and the largest scale the validator accepts (positions within 1e18,
    // docs/spec.md "Representable range"; past it a scene is refused).
    for s in [1e-20, 1e16] {
        case(
            format!("extreme_{s:e}"),
            format!("the base scene scaled by {s:e}: r^2 and |f|^2 at the edge of the f32 range"),
            base_scene().transformed(s, [0.0; 3]),
            vec![Criterion::new(Measure::NanInf, 0.0)],
            vec![],
        );
    }
    for c in &mut out {
        c.limits = known_limits(&c.name);
    }
    out
}

/// The criteria not met today, measured on the CPU and lavapipe (both give the same
/// figures; CUDA's are the coordinator's run), with the cause and the precision they
/// hold in. docs/stability.md lists them.
fn known_limits(name: &str) -> Vec<Limit> {
    use Measure::{Acne, HitMask, NanInf, Within1};
    let textbook_far = "textbook b^2 - 4ac: both terms are about 4 d^2, so in f32 no digit of r^2 survives the subtraction";
    let wall = "f32: c = |f|^2 - r^2 of a radius-1e4 wall rounds by about 1e8 * 2^-24 = 6, so each hit on it is off by about 3e-4 in t, and the mirror bounces carry it on (--precision f64 passes)";
    let ratio = "f32: a radius-R sphere's surface is known to about R * 2^-23, which is the small sphere's own size (--precision f64 passes at 1e-3 on 1e4)";
    let far = "f32: positions near 5e4 (1e6) keep only 0.004 (0.06) absolute, which moves the shading of a unit sphere visibly";
    let wgsl_rounding = "wgpu on NVIDIA's Vulkan driver: WGSL lets division and sqrt be off by a few ulp and the compiler reassociate, which moves the rays that pass within an ulp of a sphere here (lavapipe, CUDA and the CPU round correctly and pass)";
    let mut out = Vec::new();
    // (backend, precision, intersect): most limits are f32's, and the f64 sphere test
    // (--precision f64) passes those scenes; the rest hold in either precision.
    let mut add =
        |(b, p, i): (&str, &str, &str), m: Measure, why: &str| out.push(limit(b, p, i, m, why));
    match name {
        "far_small_2e3" | "far_small_4.1e3" => {
            for m in [HitMask, Acne, Within1] {
                add(("*", "f32", "textbook"), m, textbook_far);
            }
        }
        // Too few textbook hits agree with the reference's to show acne.
        "far_small_1e5" => {
            add(("*", "f32", "textbook"), HitMask, textbook_far);
            add(("*", "f32", "textbook"), Within1, textbook_far);
            add(("wgpu", "*", "robust"), Within1, wgsl_rounding);
        }
        "limb_k16" | "on_surface" => add(("wgpu", "*", "textbook"), Within1, wgsl_rounding),
        "extreme_1e-20" => {
            let why = "wgpu on NVIDIA's Vulkan driver: subnormals are flushed to zero (WGSL allows it), so at this scale a squared length (about 1e-40) is 0 and normalising it divides by 0 (CUDA and the CPU keep subnormals: no NaN there)";
            add(("wgpu", "*", "*"), NanInf, why);
        }
        "horizon_r6.4e6" => {
            let why = "f32: the radius-6.4e6 sphere's surface is known to about 0.5 (r * 2^-24), so the surface under the camera and the shadows on it move";
            add(("*", "f32", "*"), Acne, why);
            add(("*", "f32", "*"), Within1, why);
        }
        "walls_b16" | "walls_b64" | "walls_b256" => {
            add(("*", "f32", "*"), Acne, wall);
            add(("*", "f32", "*"), Within1, wall);
        }
        "ratio_1e-3_on_1e4" => {
            add(("*", "f32", "textbook"), Acne, ratio);
            add(("*", "f32", "*"), Within1, ratio);
        }
        "ratio_1e-6_on_1e6" => {
            add(("*", "f32", "*"), Acne, ratio);
            add(("*", "f32", "*"), Within1, ratio);
            let why = "f64 sphere test: the tiny sphere's centre, 1e6 from the origin, is rounded to f32 in the buffers (by up to 0.03, 3e4 of its radii), so it sits where f32 puts it, not on the big sphere";
            add(("*", "f64", "*"), Within1, why);
        }
        "translated_5e4" | "translated_1e5" => add(("*", "f32", "*"), Within1, far),
        "glass_r1e6" => {
            let why = "f32: the radius-1e6 glass floor's surface is known to about 0.06 (r * 2^-24), so the rays refracted into it and out of it start up to that far off (--precision f64 passes, and auto takes it)";
            add(("*", "f32", "*"), Within1, why);
        }
        "scaled_1e-9" => {
            let why = "textbook: SPEC's offset floor of 1e-4 is 1e5 radii at this scale, so every secondary ray is a small sphere far away, where b^2 - 4ac cancels";
            add(("*", "f32", "textbook"), Acne, why);
            add(("*", "f32", "textbook"), Within1, why);
        }
        "scaled_1e-15" => {
            let why = "textbook: SPEC's offset floor of 1e-4 puts secondary rays 1e11 radii away, where b^2 - 4ac keeps no digit of r^2 (the robust roots, which pass a sphere behind the ray over before its discriminant, render it)";
            add(("*", "*", "textbook"), Acne, why);
            add(("*", "*", "textbook"), Within1, why);
        }
        "translated_1e6" => {
            add(("*", "*", "*"), HitMask, far);
            add(("*", "f32", "*"), Acne, far);
            add(("*", "*", "*"), Within1, far);
        }
        "limb_k1" => {
            let why = "f32: primary ray directions are rounded to about 2^-24, so rays within 2^-20 r of the limb fall either side (2 of 64 columns)";
            add(("*", "*", "*"), HitMask, why);
            add(("*", "*", "*"), Within1, why);
        }
        "grazing_89.9" => {
            let why = "SPEC's offset 1e-4 max(1, |p|) along n: at 0.1 degree above the tangent a few f32 shadow rays by the terminator still hit the sphere they leave";
            add(("*", "f32", "*"), Acne, why);
        }
        _ => {}
    }
    out
}

/// The scene file of `case`: a header of comments (what it stresses, its criteria, its
/// known limits; `strata stress` reads them back) and the scene.
pub fn file_text(case: &Case) -> String {
    let mut out = format!(
        "# Stress scene {} (generated by `strata stress --generate`; edit host/src/stress/suite.rs).\n# stresses: {}\n",
        case.name, case.stresses
    );
    for c in &case.criteria {
        out += &format!("# criterion: {c}\n");
    }
    for l in &case.limits {
        out += &format!("# limit: {l}\n");
    }
    out += "\n";
    out += &case.scene.toml();
    out
}
