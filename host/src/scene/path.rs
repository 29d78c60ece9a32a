//! A camera path (`[[camera.key]]`, docs/spec.md "Camera path"): keyframes of the camera,
//! linearly interpolated, giving `strata render --frames` one camera per frame.

use super::validate::check_camera;
use super::{Camera, Scene, SceneError};

/// One key: the camera at `frame`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraKey {
    pub frame: u32,
    pub camera: Camera,
}

/// The keys of a scene file, in strictly increasing frame order; empty when it has none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CameraPath {
    pub keys: Vec<CameraKey>,
}

impl CameraPath {
    /// The frames the path covers, first key to last; None without keys.
    pub fn frames(&self) -> Option<std::ops::RangeInclusive<u32>> {
        Some(self.keys.first()?.frame..=self.keys.last()?.frame)
    }

    /// The camera of `frame`: a key's own camera at its frame, else between keys i and
    /// i + 1, with t = (frame - frame_i) / (frame_{i+1} - frame_i), every number
    /// v = v_i + t (v_{i+1} - v_i) in f64; checked by the rules of `[camera]`. `file`
    /// names the scene in messages.
    pub fn camera_at(&self, frame: u32, file: &str) -> Result<Camera, SceneError> {
        let invalid = |rule: String| SceneError::Invalid {
            file: file.to_string(),
            key: "camera.key".into(),
            value: None,
            rule,
            line: None,
        };
        let Some(range) = self.frames() else {
            return Err(invalid(
                "--frames needs a camera path: the scene has no [[camera.key]]".into(),
            ));
        };
        if !range.contains(&frame) {
            return Err(invalid(format!(
                "frame {frame} is outside the camera path, which covers frames {}..{}",
                range.start(),
                range.end()
            )));
        }
        // The last key whose frame is <= `frame`.
        let i = self.keys.partition_point(|k| k.frame <= frame) - 1;
        let a = &self.keys[i];
        if a.frame == frame {
            return Ok(a.camera);
        }
        let b = &self.keys[i + 1];
        let t = (frame - a.frame) as f64 / (b.frame - a.frame) as f64;
        let (p, q) = (&a.camera, &b.camera);
        let camera = Camera {
            position: p.position + t * (q.position - p.position),
            look_at: p.look_at + t * (q.look_at - p.look_at),
            up: p.up + t * (q.up - p.up),
            fov_y_deg: p.fov_y_deg + t * (q.fov_y_deg - p.fov_y_deg),
        };
        let prefix = format!(
            "camera.key (frame {frame}, between camera.key[{i}] and camera.key[{}])",
            i + 1
        );
        check_camera(file, &prefix, &camera)
    }
}

/// `scene` seen through `camera`.
pub fn with_camera(scene: &Scene, camera: Camera) -> Scene {
    Scene {
        camera,
        ..scene.clone()
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;

    fn key(frame: u32, x: f64, fov: f64) -> CameraKey {
        CameraKey {
            frame,
            camera: Camera {
                position: DVec3::new(x, 0.0, -10.0),
                look_at: DVec3::ZERO,
                up: DVec3::Y,
                fov_y_deg: fov,
            },
        }
    }

    #[test]
    fn keys_are_exact_and_frames_between_them_linear() {
        let path = CameraPath {
            keys: vec![key(2, 0.0, 40.0), key(6, 4.0, 60.0), key(7, -1.0, 60.0)],
        };
        assert_eq!(path.camera_at(2, "s").unwrap(), path.keys[0].camera);
        assert_eq!(path.camera_at(6, "s").unwrap(), path.keys[1].camera);
        assert_eq!(path.camera_at(7, "s").unwrap(), path.keys[2].camera);
        let c = path.camera_at(3, "s").unwrap();
        assert_eq!(c.position, DVec3::new(1.0, 0.0, -10.0));
        assert_eq!(c.fov_y_deg, 45.0);
        for outside in [0, 1, 8] {
            let e = path.camera_at(outside, "s").unwrap_err().to_string();
            assert!(e.contains("covers frames 2..7"), "{e}");
        }
        let e = CameraPath::default().camera_at(0, "s").unwrap_err();
        assert!(e.to_string().contains("no [[camera.key]]"), "{e}");
    }

    #[test]
    fn a_frame_whose_up_meets_the_view_direction_is_refused() {
        // up turns from +y to -y through zero: valid keys, an invalid frame between them.
        let mut a = key(0, 0.0, 45.0);
        let mut b = key(2, 0.0, 45.0);
        a.camera.up = DVec3::Y;
        b.camera.up = -DVec3::Y;
        let path = CameraPath { keys: vec![a, b] };
        let e = path.camera_at(1, "s.toml").unwrap_err().to_string();
        assert!(
            e.contains("camera.key (frame 1, between camera.key[0] and camera.key[1]).up"),
            "{e}"
        );
    }
}
