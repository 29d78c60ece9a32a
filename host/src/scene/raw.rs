//! The scene file exactly as written: serde shapes of SPEC "Scene file", before any rule
//! is checked. Integers are read as i64 and vectors as Vec<f64> so that an out-of-range
//! count or a vector of the wrong length reaches validation, which can name the rule,
//! instead of failing in serde with a type-level message.

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    pub image: RawImage,
    pub camera: RawCamera,
    pub render: RawRender,
    #[serde(default)]
    pub light: Vec<RawLight>,
    // Optional here so that "no spheres" is reported by validation with its rule.
    #[serde(default)]
    pub sphere: Vec<RawSphere>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawImage {
    pub width: i64,
    pub height: i64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCamera {
    pub position: Vec<f64>,
    pub look_at: Vec<f64>,
    pub up: Vec<f64>,
    pub fov_y_deg: f64,
    /// `[[camera.key]]`: the camera path of `strata render --frames` (docs/spec.md).
    #[serde(default)]
    pub key: Vec<RawCameraKey>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCameraKey {
    pub frame: i64,
    pub position: Vec<f64>,
    pub look_at: Vec<f64>,
    pub up: Option<Vec<f64>>,
    pub fov_y_deg: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRender {
    pub max_bounces: i64,
    pub background: Option<Vec<f64>>,
    pub ambient: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLight {
    pub position: Vec<f64>,
    pub color: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSphere {
    pub center: Vec<f64>,
    pub radius: f64,
    pub color: Vec<f64>,
    pub alpha: f64,
    pub specular: Option<f64>,
    pub shininess: Option<f64>,
    pub transmission: Option<f64>,
    pub ior: Option<f64>,
}

/// One `[[sphere]]` table parsed on its own (the streaming loader, `stream.rs`): the
/// same shape as the whole file's, so toml's errors name `sphere[0].key`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSphereTable {
    pub sphere: Vec<RawSphere>,
}
