//! A [`Scene`] as TOML text in the format of SPEC "Scene file", for the generated scenes
//! (`strata scene`). Numbers are written as their f32 value's shortest round-trip form:
//! the GPU backends render in f32 anyway, and it keeps the files short. The spheres stay
//! `[[sphere]]` tables, which the loader reads one at a time (`stream.rs`).

use std::io::Write;

use glam::DVec3;

use super::{Scene, DEFAULT_IOR, DEFAULT_SHININESS};

fn num(x: f64) -> String {
    let f = x as f32;
    // Display of an integral float has no decimal point, which TOML would read as an
    // integer where a float is expected.
    if f.fract() == 0.0 && f.abs() < 1e15 {
        format!("{f:.1}")
    } else {
        format!("{f}")
    }
}

fn v3(v: DVec3) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// The TOML text of `scene`, after the comment lines of `header` (each prefixed "# ").
pub fn to_toml(scene: &Scene, header: &str) -> String {
    let mut out = Vec::with_capacity(200 + 110 * scene.spheres.len());
    // Writing to a Vec cannot fail, and what is written is UTF-8.
    let _ = write_toml(scene, header, &mut out);
    String::from_utf8(out).unwrap_or_default()
}

/// [`to_toml`] into `w` as it goes, so that a file of millions of spheres is never whole
/// in memory.
pub fn write_toml(scene: &Scene, header: &str, w: &mut dyn Write) -> std::io::Result<()> {
    for line in header.lines() {
        writeln!(w, "# {line}")?;
    }
    let c = &scene.camera;
    writeln!(
        w,
        "\n[image]\nwidth = {}\nheight = {}\n\n[camera]\nposition = {}\nlook_at = {}\nup = {}\n\
         fov_y_deg = {}\n\n[render]\nmax_bounces = {}\nbackground = {}\nambient = {}\n",
        scene.width,
        scene.height,
        v3(c.position),
        v3(c.look_at),
        v3(c.up),
        num(c.fov_y_deg),
        scene.max_bounces,
        v3(scene.background),
        v3(scene.ambient)
    )?;
    for l in &scene.lights {
        writeln!(
            w,
            "[[light]]\nposition = {}\ncolor = {}\n",
            v3(l.position),
            v3(l.color)
        )?;
    }
    for s in &scene.spheres {
        write!(
            w,
            "[[sphere]]\ncenter = {}\nradius = {}\ncolor = {}\nalpha = {}\n",
            v3(s.center),
            num(s.radius),
            v3(s.color),
            num(s.alpha)
        )?;
        if s.specular != 0.0 {
            writeln!(w, "specular = {}", num(s.specular))?;
        }
        if s.shininess != DEFAULT_SHININESS {
            writeln!(w, "shininess = {}", num(s.shininess))?;
        }
        if s.transmission != 0.0 {
            writeln!(w, "transmission = {}", num(s.transmission))?;
        }
        if s.ior != DEFAULT_IOR {
            writeln!(w, "ior = {}", num(s.ior))?;
        }
    }
    Ok(())
}
