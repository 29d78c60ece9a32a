//! The viewer's controls: camera moves (orbit, pan, dolly, fly) as pure functions of the
//! scene's [`Camera`], and the keys that turn the render's knobs.

use glam::{DQuat, DVec3};
use strata::scene::Camera;

/// Radians of orbit per pixel the mouse moves.
pub const ORBIT_PER_PIXEL: f64 = 0.005;
/// Fraction of the look-at distance one wheel step dollies.
pub const DOLLY_PER_STEP: f64 = 0.1;

/// The camera's forward, right and up unit vectors (right-handed, as the renderer's
/// camera basis builds them).
fn basis(c: &Camera) -> (DVec3, DVec3, DVec3) {
    let forward = (c.look_at - c.position).normalize();
    let right = forward.cross(c.up).normalize();
    (forward, right, right.cross(forward))
}

/// The camera turned around its look-at point: `yaw` radians about its up vector, then
/// `pitch` about its right vector, stopping short of looking along the up vector (where
/// the basis would degenerate). A zero turn gives the camera back bit for bit.
pub fn orbit(c: Camera, yaw: f64, pitch: f64) -> Camera {
    if yaw == 0.0 && pitch == 0.0 {
        return c;
    }
    let up = c.up.normalize();
    let offset = c.position - c.look_at;
    let offset = DQuat::from_axis_angle(up, -yaw) * offset;
    let (_, right, _) = basis(&Camera {
        position: c.look_at + offset,
        ..c
    });
    // Keep the angle between the offset and the up vector inside (1 degree, 179 degrees).
    let angle = offset.angle_between(up);
    let limit = 1f64.to_radians();
    let pitch = pitch.clamp(limit - angle, (180f64.to_radians() - limit) - angle);
    let offset = DQuat::from_axis_angle(right, pitch) * offset;
    Camera {
        position: c.look_at + offset,
        ..c
    }
}

/// The camera and its look-at point moved together in the view plane, by `dx`, `dy`
/// pixels of a `height`-pixel image at the look-at distance (the point under the mouse
/// follows it).
pub fn pan(c: Camera, dx: f64, dy: f64, height: u32) -> Camera {
    let (_, right, up) = basis(&c);
    let distance = (c.look_at - c.position).length();
    let per_pixel = 2.0 * distance * (c.fov_y_deg.to_radians() / 2.0).tan() / height as f64;
    let shift = (-dx * right + dy * up) * per_pixel;
    Camera {
        position: c.position + shift,
        look_at: c.look_at + shift,
        ..c
    }
}

/// The camera moved toward its look-at point (`steps` > 0) or away, a fraction of the
/// distance per step, never reaching the point.
pub fn dolly(c: Camera, steps: f64) -> Camera {
    let offset = c.position - c.look_at;
    let scale = (1.0 - DOLLY_PER_STEP).powf(steps).max(1e-6);
    Camera {
        position: c.look_at + offset * scale,
        ..c
    }
}

/// The camera and its look-at point moved together: `forward` and `right` in units of
/// the look-at distance (WASD).
pub fn fly(c: Camera, forward: f64, right: f64) -> Camera {
    if forward == 0.0 && right == 0.0 {
        return c;
    }
    let (f, r, _) = basis(&c);
    let distance = (c.look_at - c.position).length();
    let shift = (f * forward + r * right) * distance;
    Camera {
        position: c.position + shift,
        look_at: c.look_at + shift,
        ..c
    }
}

/// A key that turns one of the viewer's knobs or does one thing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// One bounce more (+1) or fewer (-1).
    Bounces(i32),
    /// The next tolerance of [`TOLERANCES`].
    Tolerance,
    /// f32, f64, auto, f32, ...
    Precision,
    /// The next sphere layout the backend takes.
    Layout,
    /// split, fused, mega, auto, ...
    Pipeline,
    /// Write a PNG of the frame shown.
    Shot,
    /// Show or hide the error against the f64 reference.
    Error,
    /// Back to the scene's camera.
    Reset,
    /// Show or hide the overlay.
    Overlay,
    Quit,
}

/// The tolerances T cycles through (linear; the default, half an 8-bit level, second).
pub const TOLERANCES: [f64; 5] = [0.0, 0.5 / 255.0, 1.0 / 255.0, 4.0 / 255.0, 16.0 / 255.0];

/// The action of a key by the character it types (`+`, `p`, ...), or Escape.
pub fn action_for(text: &str) -> Option<Action> {
    Some(match text.to_ascii_lowercase().as_str() {
        "+" | "=" => Action::Bounces(1),
        "-" | "_" => Action::Bounces(-1),
        "t" => Action::Tolerance,
        "f" => Action::Precision,
        "l" => Action::Layout,
        "k" => Action::Pipeline,
        "p" => Action::Shot,
        "e" => Action::Error,
        "r" => Action::Reset,
        "h" => Action::Overlay,
        "q" | "escape" => Action::Quit,
        _ => return None,
    })
}

/// The item after `now` in `all` (the first where `now` is not there).
pub fn next<T: PartialEq + Copy>(all: &[T], now: T) -> T {
    let i = all.iter().position(|&v| v == now).map_or(0, |i| i + 1);
    all[i % all.len()]
}

/// The key help of the overlay, short lines that fit a small window.
pub const HELP: [&str; 3] = [
    "drag: orbit  right/middle drag: pan  wheel: dolly  WASD: fly  R: reset",
    "+/-: bounces  T: tolerance  F: precision  L: layout  K: pipeline",
    "P: PNG and camera  E: error vs f64  H: overlay  Esc: quit",
];

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera {
            position: DVec3::new(0.0, 2.0, -10.0),
            look_at: DVec3::new(1.0, 0.0, 0.0),
            up: DVec3::Y,
            fov_y_deg: 45.0,
        }
    }

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-9
    }

    #[test]
    fn a_full_orbit_comes_back_and_keeps_the_distance() {
        let c = camera();
        assert_eq!(orbit(c, 0.0, 0.0), c, "a zero turn is the camera itself");
        let d = (c.position - c.look_at).length();
        let mut o = c;
        for _ in 0..8 {
            o = orbit(o, std::f64::consts::TAU / 8.0, 0.0);
            assert!(((o.position - o.look_at).length() - d).abs() < 1e-9);
            assert_eq!(o.look_at, c.look_at);
        }
        assert!(close(o.position, c.position), "{:?}", o.position);
        let half = orbit(c, std::f64::consts::PI, 0.0);
        assert!(!close(half.position, c.position));
    }

    #[test]
    fn pitch_stops_short_of_the_up_vector() {
        let o = orbit(camera(), 0.0, 10.0);
        let angle = (o.position - o.look_at)
            .angle_between(DVec3::Y)
            .to_degrees();
        assert!(
            (0.99..1.01).contains(&angle) || (178.99..179.01).contains(&angle),
            "{angle}"
        );
        let forward = (o.look_at - o.position).normalize();
        assert!(
            forward.cross(o.up).length() > 1e-3,
            "the basis stays defined"
        );
    }

    #[test]
    fn pan_and_fly_move_both_points_and_dolly_never_passes_the_look_at() {
        let c = camera();
        for m in [pan(c, 30.0, -12.0, 512), fly(c, 0.1, -0.2)] {
            assert!(close(m.position - c.position, m.look_at - c.look_at));
            assert!(!close(m.position, c.position));
        }
        let near = dolly(c, 1000.0);
        let d = (near.position - near.look_at).length();
        assert!(d > 0.0 && d < 1e-3, "{d}");
        let far = dolly(c, -3.0);
        assert!((far.position - far.look_at).length() > (c.position - c.look_at).length());
        assert!(close(
            (far.position - far.look_at).normalize(),
            (c.position - c.look_at).normalize()
        ));
    }

    #[test]
    fn keys_and_cycles() {
        assert_eq!(action_for("+"), Some(Action::Bounces(1)));
        assert_eq!(action_for("P"), Some(Action::Shot));
        assert_eq!(action_for("Escape"), Some(Action::Quit));
        assert_eq!(action_for("z"), None);
        assert_eq!(next(&[1, 2, 3], 3), 1);
        assert_eq!(next(&[1, 2, 3], 1), 2);
        assert_eq!(next(&[1, 2, 3], 9), 1);
    }
}
