//! The rules of SPEC "Scene file", checked in file order so the first error reported is
//! the first one a reader meets.
//!
//! Beyond SPEC's words (its "choose what a careful renderer would"): every number must
//! also be finite in f32, because the GPU backends render the same scene rounded to f32
//! and a value that overflows there would make the backends disagree; and a radius or
//! shininess must stay > 0 after that rounding. Positions (camera, lights, sphere
//! centres) and radii are held to MAX_EXTENT, inside which the squares and sums of the
//! f32 intersection and shading stay finite (docs/spec.md, "Representable range").

use glam::DVec3;

use super::path::{CameraKey, CameraPath};
use super::raw::{RawLight, RawScene, RawSphere};
use super::{
    Camera, Light, Scene, SceneError, Sphere, DEFAULT_AMBIENT, DEFAULT_IOR, DEFAULT_SHININESS,
    MAX_BOUNCES, MAX_EXTENT, MAX_IMAGE_SIDE,
};

/// The rule broken by a position or radius past MAX_EXTENT.
const EXTENT_RULE: &str = "must be within 1e18 in absolute value: past it the f32 backends' \
                           intersection overflows (docs/spec.md, \"Representable range\")";

/// Smallest sine of the angle between `up` and the view direction: below it the camera's
/// right vector, cross(f, up) normalised, is dominated by rounding.
const MIN_UP_SINE: f64 = 1e-6;

type Result<T> = std::result::Result<T, SceneError>;

/// The scene of `raw` checked by every rule, with its camera path (`[[camera.key]]`,
/// checked after `[camera]`).
pub fn validate_with_path(raw: &RawScene, file: &str) -> Result<(Scene, CameraPath)> {
    let (mut scene, path) = validate_head(raw, file)?;
    if raw.sphere.is_empty() {
        return Err(no_spheres(file));
    }
    scene.spheres = raw
        .sphere
        .iter()
        .enumerate()
        .map(|(i, s)| sphere(file, i, s))
        .collect::<Result<Vec<_>>>()?;
    Ok((scene, path))
}

/// Every rule but the spheres' (`raw.sphere` is not read): the scene comes back with no
/// spheres, for the caller to add them ([`sphere`] checks each).
pub fn validate_head(raw: &RawScene, file: &str) -> Result<(Scene, CameraPath)> {
    let v = Validator { file };
    let width = v.side("image.width", raw.image.width)?;
    let height = v.side("image.height", raw.image.height)?;
    let camera = v.camera(raw)?;
    let path = v.camera_path(raw, &camera)?;
    let r = &raw.render;
    let max_bounces = v.int_in("render.max_bounces", r.max_bounces, 0, MAX_BOUNCES)?;
    let background = match &r.background {
        Some(c) => v.colour("render.background", c)?,
        None => DVec3::ZERO,
    };
    let ambient = match &r.ambient {
        Some(c) => v.colour("render.ambient", c)?,
        None => DVec3::from_array(DEFAULT_AMBIENT),
    };
    let lights = raw
        .light
        .iter()
        .enumerate()
        .map(|(i, l)| v.light(i, l))
        .collect::<Result<Vec<_>>>()?;
    let scene = Scene {
        width,
        height,
        camera,
        max_bounces,
        background,
        ambient,
        lights,
        spheres: Vec::new(),
    };
    Ok((scene, path))
}

/// The error of a scene without spheres.
pub fn no_spheres(file: &str) -> SceneError {
    Validator { file }.err("sphere", None, "at least one [[sphere]] is required")
}

/// `sphere[i]` checked by the rules of `[[sphere]]`.
pub fn sphere(file: &str, i: usize, s: &RawSphere) -> Result<Sphere> {
    Validator { file }.sphere(i, s)
}

/// The range of an integer key, for the message of a value past i64 (which serde refuses
/// before validation sees it): the ranges [`validate_head`] checks.
pub fn integer_range(key: &str) -> Option<(u32, u32)> {
    match key {
        "image.width" | "image.height" => Some((1, MAX_IMAGE_SIDE)),
        "render.max_bounces" => Some((0, MAX_BOUNCES)),
        k if k.starts_with("camera.key[") && k.ends_with("].frame") => Some((0, u32::MAX)),
        _ => None,
    }
}

/// The interpolated camera of a frame checked by the rules of `[camera]`, its keys named
/// `prefix.position` and so on (a path's keys can be valid and a frame between them not:
/// `up` turning through the view direction).
pub fn check_camera(file: &str, prefix: &str, c: &Camera) -> Result<Camera> {
    Validator { file }.camera_at(
        prefix,
        &c.position.to_array(),
        &c.look_at.to_array(),
        &c.up.to_array(),
        c.fov_y_deg,
    )
}

struct Validator<'a> {
    file: &'a str,
}

/// A number as a reader would write it: Display's shortest round-trip form, in exponent
/// form when that would be a long run of zeros (f64's Display never uses an exponent).
fn show(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-6..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

fn show_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| show(x)).collect();
    format!("[{}]", parts.join(", "))
}

fn show3(v: DVec3) -> String {
    show_vec(&v.to_array())
}

impl Validator<'_> {
    fn err(&self, key: &str, value: Option<String>, rule: &str) -> SceneError {
        SceneError::Invalid {
            file: self.file.to_string(),
            key: key.to_string(),
            value,
            rule: rule.to_string(),
            line: None,
        }
    }

    fn int_in(&self, key: &str, x: i64, lo: u32, hi: u32) -> Result<u32> {
        if x < lo as i64 || x > hi as i64 {
            return Err(self.err(key, Some(x.to_string()), &format!("must be in {lo}..={hi}")));
        }
        Ok(x as u32)
    }

    fn side(&self, key: &str, x: i64) -> Result<u32> {
        self.int_in(key, x, 1, MAX_IMAGE_SIDE)
    }

    /// Finite in f64 and in f32 (see the module comment).
    fn number(&self, key: &str, x: f64, shown: &dyn Fn() -> String) -> Result<f64> {
        if !x.is_finite() {
            return Err(self.err(key, Some(shown()), "must be finite (no nan or inf)"));
        }
        if x.abs() > f32::MAX as f64 {
            return Err(self.err(
                key,
                Some(shown()),
                "must be finite in f32 (|x| <= 3.4e38): the GPU backends render in f32",
            ));
        }
        Ok(x)
    }

    fn scalar(&self, key: &str, x: f64) -> Result<f64> {
        self.number(key, x, &|| show(x))
    }

    /// > 0, also once rounded to f32 (a radius of 1e-50 is no sphere on the GPU).
    fn positive(&self, key: &str, x: f64) -> Result<()> {
        // `number` has already refused NaN, so the plain comparison is the whole rule.
        if x <= 0.0 {
            return Err(self.err(key, Some(show(x)), "must be > 0"));
        }
        if x as f32 <= 0.0 {
            return Err(self.err(
                key,
                Some(show(x)),
                "must be > 0 in f32 too (>= 1.4e-45): the GPU backends render in f32",
            ));
        }
        Ok(())
    }

    /// A position: a vec3 with every |coordinate| <= MAX_EXTENT.
    fn position(&self, key: &str, v: &[f64]) -> Result<DVec3> {
        let p = self.vec3(key, v)?;
        if p.abs().max_element() > MAX_EXTENT {
            return Err(self.err(key, Some(show3(p)), EXTENT_RULE));
        }
        Ok(p)
    }

    fn vec3(&self, key: &str, v: &[f64]) -> Result<DVec3> {
        if v.len() != 3 {
            return Err(self.err(
                key,
                Some(show_vec(v)),
                &format!("must be exactly 3 numbers, not {}", v.len()),
            ));
        }
        for &x in v {
            self.number(key, x, &|| show_vec(v))?;
        }
        Ok(DVec3::new(v[0], v[1], v[2]))
    }

    /// A colour: three finite numbers, each >= 0 (linear and unclamped, so > 1 is fine).
    fn colour(&self, key: &str, v: &[f64]) -> Result<DVec3> {
        let c = self.vec3(key, v)?;
        if c.min_element() < 0.0 {
            return Err(self.err(key, Some(show3(c)), "every component must be >= 0"));
        }
        Ok(c)
    }

    fn camera(&self, raw: &RawScene) -> Result<Camera> {
        let c = &raw.camera;
        self.camera_at("camera", &c.position, &c.look_at, &c.up, c.fov_y_deg)
    }

    /// The rules of `[camera]` for the camera whose keys are under `prefix`.
    fn camera_at(
        &self,
        prefix: &str,
        position: &[f64],
        look_at: &[f64],
        up: &[f64],
        fov: f64,
    ) -> Result<Camera> {
        let key = |k: &str| format!("{prefix}.{k}");
        let position = self.position(&key("position"), position)?;
        let look_at = self.vec3(&key("look_at"), look_at)?;
        let up = self.vec3(&key("up"), up)?;
        let fov = self.scalar(&key("fov_y_deg"), fov)?;
        if position == look_at {
            return Err(self.err(
                &key("look_at"),
                Some(show3(look_at)),
                &format!("must differ from {} (no view direction)", key("position")),
            ));
        }
        let f = (look_at - position).normalize();
        if !f.is_finite() {
            return Err(self.err(
                &key("look_at"),
                Some(show3(look_at)),
                &format!(
                    "is too close to {} to give a view direction: normalize(look_at - \
                     position) underflows in f64",
                    key("position")
                ),
            ));
        }
        if up == DVec3::ZERO {
            return Err(self.err(
                &key("up"),
                Some(show3(up)),
                "must not be zero: it gives the camera's roll",
            ));
        }
        // The camera's right vector is normalize(cross(f, up)) (camera.rs): a `up` too
        // short for f64 makes it NaN, which the parallel test would let through.
        let u = up.normalize();
        let too_short = || {
            self.err(
                &key("up"),
                Some(show3(up)),
                "is too short: the camera's right vector, normalize(cross(look_at - \
                 position, up)), underflows in f64",
            )
        };
        if !u.is_finite() {
            return Err(too_short());
        }
        if f.cross(u).length() < MIN_UP_SINE {
            return Err(self.err(
                &key("up"),
                Some(show3(up)),
                &format!(
                    "must not be parallel to look_at - position ({})",
                    show3(look_at - position)
                ),
            ));
        }
        if !f.cross(up).normalize().is_finite() {
            return Err(too_short());
        }
        if fov <= 0.0 || fov >= 180.0 {
            return Err(self.err(
                &key("fov_y_deg"),
                Some(show(fov)),
                "must be in 0 < fov < 180",
            ));
        }
        Ok(Camera {
            position,
            look_at,
            up,
            fov_y_deg: fov,
        })
    }

    /// `[[camera.key]]`, in file order: frames strictly increasing, each key a camera by
    /// the rules of `[camera]` (`up` and `fov_y_deg` default to `[camera]`'s).
    fn camera_path(&self, raw: &RawScene, still: &Camera) -> Result<CameraPath> {
        let mut keys: Vec<CameraKey> = Vec::with_capacity(raw.camera.key.len());
        for (i, k) in raw.camera.key.iter().enumerate() {
            let prefix = format!("camera.key[{i}]");
            let frame = self.int_in(&format!("{prefix}.frame"), k.frame, 0, u32::MAX)?;
            if let Some(last) = keys.last() {
                if frame <= last.frame {
                    return Err(self.err(
                        &format!("{prefix}.frame"),
                        Some(frame.to_string()),
                        &format!(
                            "must be greater than camera.key[{}].frame ({}): keys are in frame order",
                            i - 1,
                            last.frame
                        ),
                    ));
                }
            }
            let up = k.up.clone().unwrap_or_else(|| still.up.to_array().to_vec());
            let fov = k.fov_y_deg.unwrap_or(still.fov_y_deg);
            let camera = self.camera_at(&prefix, &k.position, &k.look_at, &up, fov)?;
            keys.push(CameraKey { frame, camera });
        }
        Ok(CameraPath { keys })
    }

    fn light(&self, i: usize, l: &RawLight) -> Result<Light> {
        Ok(Light {
            position: self.position(&format!("light[{i}].position"), &l.position)?,
            color: self.colour(&format!("light[{i}].color"), &l.color)?,
        })
    }

    fn sphere(&self, i: usize, s: &RawSphere) -> Result<Sphere> {
        let key = |k: &str| format!("sphere[{i}].{k}");
        let center = self.position(&key("center"), &s.center)?;
        let radius = self.scalar(&key("radius"), s.radius)?;
        self.positive(&key("radius"), radius)?;
        if radius > MAX_EXTENT {
            return Err(self.err(&key("radius"), Some(show(radius)), EXTENT_RULE));
        }
        let color = self.colour(&key("color"), &s.color)?;
        let alpha = self.scalar(&key("alpha"), s.alpha)?;
        if !(0.0..=1.0).contains(&alpha) {
            return Err(self.err(&key("alpha"), Some(show(alpha)), "must be in [0, 1]"));
        }
        let specular = self.scalar(&key("specular"), s.specular.unwrap_or(0.0))?;
        if specular < 0.0 {
            return Err(self.err(&key("specular"), Some(show(specular)), "must be >= 0"));
        }
        let shininess = self.scalar(&key("shininess"), s.shininess.unwrap_or(DEFAULT_SHININESS))?;
        self.positive(&key("shininess"), shininess)?;
        let transmission = self.scalar(&key("transmission"), s.transmission.unwrap_or(0.0))?;
        if !(0.0..=1.0).contains(&transmission) {
            return Err(self.err(
                &key("transmission"),
                Some(show(transmission)),
                "must be in [0, 1]",
            ));
        }
        if alpha + transmission > 1.0 {
            return Err(self.err(
                &key("transmission"),
                Some(show(transmission)),
                &format!(
                    "alpha + transmission must be <= 1, and alpha = {} makes it {}: the \
                     local colour's weight is 1 - alpha - transmission",
                    show(alpha),
                    show(alpha + transmission)
                ),
            ));
        }
        let ior = self.scalar(&key("ior"), s.ior.unwrap_or(DEFAULT_IOR))?;
        self.positive(&key("ior"), ior)?;
        Ok(Sphere {
            center,
            radius,
            color,
            alpha,
            specular,
            shininess,
            transmission,
            ior,
        })
    }
}
