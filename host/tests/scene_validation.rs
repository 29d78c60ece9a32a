//! Every rule of SPEC "Scene file": a bad scene per rule, checked by its whole message
//! (file, key with index, rule), and a good scene checked value by value.

use glam::DVec3;
use strata::scene::{parse, SceneError, DEFAULT_AMBIENT, DEFAULT_IOR, DEFAULT_SHININESS};

const FILE: &str = "scenes/x.toml";

/// Four spheres (so sphere[3] exists), two lights; render.background/ambient and the
/// optional sphere keys of sphere[0] left out to exercise the defaults.
const GOOD: &str = r#"
[image]
width = 320
height = 200

[camera]
position = [0.0, 2.0, -12.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_y_deg = 50.0

[render]
max_bounces = 3

[[light]]
position = [5.0, 10.0, -5.0]
color = [1.0, 1.0, 1.0]

[[light]]
position = [-5.0, 3.0, -2.0]
color = [0.5, 0.25, 0.0]

[[sphere]]
center = [0.0, 0.0, 0.0]
radius = 1.0
color = [0.8, 0.2, 0.2]
alpha = 0.3

[[sphere]]
center = [2.0, 0.0, 1.0]
radius = 0.5
color = [0.2, 0.8, 0.2]
alpha = 0.0
specular = 0.7
shininess = 8.0

[[sphere]]
center = [-2.0, 0.0, 1.0]
radius = 0.75
color = [0.2, 0.2, 0.8]
alpha = 1.0
specular = 0.0

[[sphere]]
center = [0, -101, 0]
radius = 100
color = [0.5, 0.5, 0.5]
alpha = 0.5
"#;

/// GOOD with the `nth` (0-based) occurrence of `from` replaced by `to`; panics if there
/// is no such occurrence, so a test cannot silently test the good scene.
fn edit_nth(from: &str, nth: usize, to: &str) -> String {
    let (at, _) = GOOD
        .match_indices(from)
        .nth(nth)
        .unwrap_or_else(|| panic!("GOOD has no occurrence {nth} of {from:?}"));
    format!("{}{}{}", &GOOD[..at], to, &GOOD[at + from.len()..])
}

fn edit(from: &str, to: &str) -> String {
    edit_nth(from, 0, to)
}

fn error_of(text: &str) -> String {
    match parse(text, FILE) {
        Ok(s) => panic!("expected an error, got a scene: {s:?}"),
        Err(e) => e.to_string(),
    }
}

#[track_caller]
fn assert_error(text: &str, expected: &str) {
    assert_eq!(error_of(text), expected);
}

#[test]
fn good_scene_parses_with_defaults() {
    let s = parse(GOOD, FILE).expect("GOOD is valid");
    assert_eq!((s.width, s.height, s.max_bounces), (320, 200, 3));
    assert_eq!(s.camera.position, DVec3::new(0.0, 2.0, -12.0));
    assert_eq!(s.camera.look_at, DVec3::ZERO);
    assert_eq!(s.camera.up, DVec3::Y);
    assert_eq!(s.camera.fov_y_deg, 50.0);
    assert_eq!(
        s.background,
        DVec3::ZERO,
        "SPEC: background defaults to black"
    );
    assert_eq!(s.ambient, DVec3::from_array(DEFAULT_AMBIENT));
    assert_eq!(DEFAULT_AMBIENT, [0.1, 0.1, 0.1], "SPEC's default ambient");
    assert_eq!(s.lights.len(), 2);
    assert_eq!(s.lights[1].position, DVec3::new(-5.0, 3.0, -2.0));
    assert_eq!(s.lights[1].color, DVec3::new(0.5, 0.25, 0.0));
    assert_eq!(s.spheres.len(), 4);
    let s0 = &s.spheres[0];
    assert_eq!((s0.center, s0.radius), (DVec3::ZERO, 1.0));
    assert_eq!((s0.color, s0.alpha), (DVec3::new(0.8, 0.2, 0.2), 0.3));
    assert_eq!(s0.specular, 0.0, "SPEC: specular defaults to 0");
    assert_eq!(s0.shininess, DEFAULT_SHININESS);
    assert_eq!(DEFAULT_SHININESS, 32.0, "SPEC's default shininess");
    assert_eq!((s0.transmission, s0.ior), (0.0, DEFAULT_IOR));
    assert_eq!(DEFAULT_IOR, 1.5, "SPEC's default ior");
    assert!(s.glass().is_none());
    assert_eq!((s.spheres[1].specular, s.spheres[1].shininess), (0.7, 8.0));
    assert_eq!(s.spheres[2].alpha, 1.0);
    // Integers are accepted where numbers are expected.
    assert_eq!(s.spheres[3].center, DVec3::new(0.0, -101.0, 0.0));
    assert_eq!(s.spheres[3].radius, 100.0);
}

#[test]
fn explicit_render_values_are_kept() {
    let text = edit(
        "max_bounces = 3",
        "max_bounces = 0\nbackground = [0.2, 0.3, 0.4]\nambient = [0, 0, 0]",
    );
    let s = parse(&text, FILE).unwrap();
    assert_eq!(s.max_bounces, 0);
    assert_eq!(s.background, DVec3::new(0.2, 0.3, 0.4));
    assert_eq!(s.ambient, DVec3::ZERO);
}

#[test]
fn no_lights_is_valid() {
    let text = GOOD.replace("[[light]]", "[[unused]]");
    assert!(error_of(&text).contains("unused"));
    let mut text = GOOD.to_string();
    for _ in 0..2 {
        let at = text.find("[[light]]").unwrap();
        let end = text[at..].find("\n\n").unwrap() + at;
        text.replace_range(at..end, "");
    }
    assert!(parse(&text, FILE).unwrap().lights.is_empty());
}

#[test]
fn the_example_message_of_the_brief() {
    assert_error(
        &edit("radius = 100", "radius = -1"),
        "scenes/x.toml: sphere[3].radius = -1: must be > 0",
    );
}

// --- structure: unknown keys, missing keys, wrong types, syntax ---

#[test]
fn unknown_keys() {
    assert_error(
        &format!("colour = 1\n{GOOD}"),
        "scenes/x.toml: colour: unknown key (expected image, camera, render, light, sphere) (line 1)",
    );
    assert_error(
        &edit("height = 200", "height = 200\ndepth = 3"),
        "scenes/x.toml: image.depth: unknown key (expected width or height) (line 5)",
    );
    assert_error(
        &edit_nth("radius = 0.5", 0, "radus = 0.5"),
        "scenes/x.toml: sphere[1].radus: unknown key (expected center, radius, color, \
         alpha, specular, shininess, transmission, ior) (line 31)",
    );
    assert_error(
        &edit_nth("color = [1.0, 1.0, 1.0]", 0, "colour = [1.0, 1.0, 1.0]"),
        "scenes/x.toml: light[0].colour: unknown key (expected position or color) (line 17)",
    );
}

#[test]
fn missing_required_keys() {
    // toml reports a missing key at its table's header, hence the header's line.
    for (removed, expected) in [
        (
            "width = 320\n",
            "image.width: missing required key (line 2)",
        ),
        (
            "up = [0.0, 1.0, 0.0]\n",
            "camera.up: missing required key (line 6)",
        ),
        (
            "fov_y_deg = 50.0\n",
            "camera.fov_y_deg: missing required key (line 6)",
        ),
        (
            "max_bounces = 3\n",
            "render.max_bounces: missing required key (line 12)",
        ),
        (
            "radius = 0.5\n",
            "sphere[1].radius: missing required key (line 29)",
        ),
        (
            "alpha = 0.3\n",
            "sphere[0].alpha: missing required key (line 23)",
        ),
        (
            "color = [0.5, 0.25, 0.0]\n",
            "light[1].color: missing required key (line 19)",
        ),
    ] {
        assert_error(&edit(removed, ""), &format!("{FILE}: {expected}"));
    }
}

#[test]
fn missing_tables() {
    assert_error(
        &edit("[render]\nmax_bounces = 3\n", ""),
        "scenes/x.toml: render: missing required key",
    );
    assert_error(
        &edit("[image]\nwidth = 320\nheight = 200\n", ""),
        "scenes/x.toml: image: missing required key",
    );
    assert_error("", "scenes/x.toml: image: missing required key");
}

#[test]
fn wrong_types() {
    assert_error(
        &edit("width = 320", "width = \"320\""),
        "scenes/x.toml: image.width = \"320\": must be an integer, not a string (line 3)",
    );
    assert_error(
        &edit("width = 320", "width = 320.5"),
        "scenes/x.toml: image.width = 320.5: must be an integer, not a float (line 3)",
    );
    assert_error(
        &edit("radius = 100", "radius = \"big\""),
        "scenes/x.toml: sphere[3].radius = \"big\": must be a number, not a string (line 46)",
    );
    assert_error(
        &edit("alpha = 0.3", "alpha = true"),
        "scenes/x.toml: sphere[0].alpha = true: must be a number, not a boolean (line 27)",
    );
    assert_error(
        &edit("center = [0.0, 0.0, 0.0]", "center = 0.0"),
        "scenes/x.toml: sphere[0].center = 0.0: must be an array of 3 numbers, not a float \
         (line 24)",
    );
    assert_error(
        &edit("up = [0.0, 1.0, 0.0]", "up = [0.0, \"y\", 0.0]"),
        "scenes/x.toml: camera.up[1] = \"y\": must be a number, not a string (line 9)",
    );
    assert_error(
        &edit("[image]\nwidth = 320\nheight = 200\n", "image = 3\n"),
        "scenes/x.toml: image = 3: must be a table, not an integer (line 2)",
    );
}

/// An integer past i64 is refused by serde before validation sees it: the message gives
/// the key's range as validation would, not "must be an integer, not an integer".
#[test]
fn integers_past_i64_give_the_range() {
    for n in [
        "99999999999999999999",
        "9999999999999999999",
        "-99999999999999999999",
    ] {
        assert_error(
            &edit("max_bounces = 3", &format!("max_bounces = {n}")),
            &format!("scenes/x.toml: render.max_bounces = {n}: must be in 0..=1024 (line 13)"),
        );
    }
    assert_error(
        &edit("width = 320", "width = 99999999999999999999"),
        "scenes/x.toml: image.width = 99999999999999999999: must be in 1..=16384 (line 3)",
    );
    assert_error(
        &edit("radius = 100", "radius = 99999999999999999999"),
        "scenes/x.toml: sphere[3].radius = 99999999999999999999: is past the range of a TOML \
         integer (64 bits): write it as a float (99999999999999999999.0) (line 46)",
    );
    // As a float it is a number like any other.
    assert_error(
        &edit("radius = 100", "radius = 99999999999999999999.0"),
        "scenes/x.toml: sphere[3].radius = 1e20: must be within 1e18 in absolute value: past \
         it the f32 backends' intersection overflows (docs/spec.md, \"Representable range\")",
    );
}

/// `[light]` written for `[[light]]` (and the same for the other arrays of tables).
#[test]
fn a_table_where_an_array_of_tables_belongs() {
    let one_light = GOOD.replacen("[[light]]", "[light]", 1).replacen(
        "[[light]]\nposition = [-5.0, 3.0, -2.0]\ncolor = [0.5, 0.25, 0.0]\n",
        "",
        1,
    );
    assert_error(
        &one_light,
        "scenes/x.toml: light: must be an array of tables ([[light]]), not a table (line 15)",
    );
    let head = &GOOD[..GOOD.find("[[sphere]]").unwrap()];
    let e = error_of(&format!(
        "{head}[sphere]\ncenter = [0, 0, 0]\nradius = 1\ncolor = [1, 1, 1]\nalpha = 0\n"
    ));
    assert!(
        e.contains("sphere") && e.contains("must be an array of tables ([[sphere]]), not a table"),
        "{e}"
    );
    let e = error_of(&edit(
        "fov_y_deg = 50.0",
        "fov_y_deg = 50.0\n\n[camera.key]\nframe = 0\nposition = [0, 0, -5]\nlook_at = [0, 0, 0]",
    ));
    assert!(
        e.contains("camera.key")
            && e.contains("must be an array of tables ([[camera.key]]), not a table"),
        "{e}"
    );
    // A vector is still "an array of 3 numbers".
    assert!(
        error_of(&edit("center = [0.0, 0.0, 0.0]", "center = {x = 0}"))
            .contains("must be an array of 3 numbers, not a table")
    );
}

#[test]
fn toml_syntax_errors_name_file_and_line() {
    let e = error_of(&edit("width = 320", "width = = 320"));
    assert!(e.starts_with("scenes/x.toml: line 3, column 9: "), "{e}");
    assert_error(
        &edit("height = 200", "height = 200\nwidth = 1"),
        "scenes/x.toml: line 5, column 1: duplicate key `width`",
    );
    // A [table] where an array of tables was started is a TOML error too.
    assert_error(
        &edit_nth("[[sphere]]", 1, "[sphere]"),
        "scenes/x.toml: line 29, column 2: duplicate key `sphere`",
    );
}

#[test]
fn unreadable_file_names_path_and_os_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nope.toml");
    let e = strata::scene::load(&path).unwrap_err();
    assert!(matches!(e, SceneError::Read { .. }));
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("{}: ", path.display())), "{msg}");
    assert!(msg.contains("No such file"), "{msg}");
    // A directory is unreadable as a file too.
    let msg = strata::scene::load(dir.path()).unwrap_err().to_string();
    assert!(
        msg.starts_with(&format!("{}: ", dir.path().display())),
        "{msg}"
    );
}

#[test]
fn load_names_the_path_in_rule_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, edit("alpha = 0.3", "alpha = 2")).unwrap();
    let msg = strata::scene::load(&path).unwrap_err().to_string();
    assert_eq!(
        msg,
        format!("{}: sphere[0].alpha = 2: must be in [0, 1]", path.display())
    );
}

// --- numbers: nan, inf, f32 range ---

#[test]
fn nan_and_infinity_are_rejected() {
    assert_error(
        &edit("radius = 100", "radius = nan"),
        "scenes/x.toml: sphere[3].radius = NaN: must be finite (no nan or inf)",
    );
    assert_error(
        &edit("center = [2.0, 0.0, 1.0]", "center = [inf, 0.0, 1.0]"),
        "scenes/x.toml: sphere[1].center = [inf, 0, 1]: must be finite (no nan or inf)",
    );
    assert_error(
        &edit("fov_y_deg = 50.0", "fov_y_deg = nan"),
        "scenes/x.toml: camera.fov_y_deg = NaN: must be finite (no nan or inf)",
    );
    assert_error(
        &edit("color = [0.5, 0.25, 0.0]", "color = [0.5, -inf, 0.0]"),
        "scenes/x.toml: light[1].color = [0.5, -inf, 0]: must be finite (no nan or inf)",
    );
    assert_error(
        &edit(
            "position = [5.0, 10.0, -5.0]",
            "position = [5.0, +inf, -5.0]",
        ),
        "scenes/x.toml: light[0].position = [5, inf, -5]: must be finite (no nan or inf)",
    );
    assert_error(
        &edit("alpha = 0.3", "alpha = -nan"),
        "scenes/x.toml: sphere[0].alpha = NaN: must be finite (no nan or inf)",
    );
    assert_error(
        &edit("specular = 0.7", "specular = inf"),
        "scenes/x.toml: sphere[1].specular = inf: must be finite (no nan or inf)",
    );
    assert_error(
        &edit("shininess = 8.0", "shininess = inf"),
        "scenes/x.toml: sphere[1].shininess = inf: must be finite (no nan or inf)",
    );
    assert_error(
        &edit("max_bounces = 3", "max_bounces = 3\nambient = [nan, 0, 0]"),
        "scenes/x.toml: render.ambient = [NaN, 0, 0]: must be finite (no nan or inf)",
    );
    assert_error(
        &edit(
            "position = [0.0, 2.0, -12.0]",
            "position = [0.0, 2.0, -inf]",
        ),
        "scenes/x.toml: camera.position = [0, 2, -inf]: must be finite (no nan or inf)",
    );
}

#[test]
fn numbers_beyond_f32_are_rejected() {
    assert_error(
        &edit("radius = 100", "radius = 1e39"),
        "scenes/x.toml: sphere[3].radius = 1e39: must be finite in f32 (|x| <= 3.4e38): the GPU backends render in f32",
    );
    // A radius that rounds to 0 in f32 is no sphere on the GPU.
    assert_error(
        &edit("radius = 100", "radius = 1e-50"),
        "scenes/x.toml: sphere[3].radius = 1e-50: must be > 0 in f32 too (>= 1.4e-45): \
         the GPU backends render in f32",
    );
}

// --- image ---

#[test]
fn image_sides_are_1_to_16384() {
    for (from, to, key, shown) in [
        ("width = 320", "width = 0", "image.width", "0"),
        ("width = 320", "width = 16385", "image.width", "16385"),
        ("width = 320", "width = -1", "image.width", "-1"),
        ("height = 200", "height = 0", "image.height", "0"),
        (
            "height = 200",
            "height = 99999999999",
            "image.height",
            "99999999999",
        ),
    ] {
        assert_error(
            &edit(from, to),
            &format!("scenes/x.toml: {key} = {shown}: must be in 1..=16384"),
        );
    }
    let s = parse(
        &edit("width = 320", "width = 16384").replace("height = 200", "height = 1"),
        FILE,
    )
    .unwrap();
    assert_eq!((s.width, s.height), (16384, 1));
}

// --- camera ---

#[test]
fn fov_is_strictly_between_0_and_180() {
    for fov in ["0", "0.0", "180", "180.0", "-5", "360"] {
        let e = error_of(&edit("fov_y_deg = 50.0", &format!("fov_y_deg = {fov}")));
        let shown: f64 = fov.parse().unwrap();
        assert_eq!(
            e,
            format!("scenes/x.toml: camera.fov_y_deg = {shown}: must be in 0 < fov < 180")
        );
    }
    for fov in ["0.001", "179.9"] {
        parse(
            &edit("fov_y_deg = 50.0", &format!("fov_y_deg = {fov}")),
            FILE,
        )
        .unwrap();
    }
}

#[test]
fn up_must_not_be_parallel_to_the_view_direction() {
    // The view direction is (0, -2, 12).
    assert_error(
        &edit("up = [0.0, 1.0, 0.0]", "up = [0.0, -1.0, 6.0]"),
        "scenes/x.toml: camera.up = [0, -1, 6]: must not be parallel to look_at - position \
         ([0, -2, 12])",
    );
    assert_error(
        &edit("up = [0.0, 1.0, 0.0]", "up = [0.0, 2.0, -12.0]"),
        "scenes/x.toml: camera.up = [0, 2, -12]: must not be parallel to look_at - position \
         ([0, -2, 12])",
    );
    // Zero is no direction at all, and too short a `up` gives no right vector in f64.
    assert_error(
        &edit("up = [0.0, 1.0, 0.0]", "up = [0, 0, 0]"),
        "scenes/x.toml: camera.up = [0, 0, 0]: must not be zero: it gives the camera's roll",
    );
    for tiny in ["[1e-300, 0, 0]", "[0, 0, 1e-170]"] {
        let e = error_of(&edit("up = [0.0, 1.0, 0.0]", &format!("up = {tiny}")));
        assert!(
            e.contains("camera.up = [") && e.contains("is too short"),
            "{tiny}: {e}"
        );
    }
    assert_error(
        &edit(
            "position = [0.0, 2.0, -12.0]",
            "position = [0.0, 0.0, 1e-200]",
        ),
        "scenes/x.toml: camera.look_at = [0, 0, 0]: is too close to camera.position to give \
         a view direction: normalize(look_at - position) underflows in f64",
    );
    // Tilted but not parallel is fine.
    parse(&edit("up = [0.0, 1.0, 0.0]", "up = [0.0, 0.0, 1.0]"), FILE).unwrap();
}

#[test]
fn position_must_differ_from_look_at() {
    assert_error(
        &edit("look_at = [0.0, 0.0, 0.0]", "look_at = [0, 2, -12]"),
        "scenes/x.toml: camera.look_at = [0, 2, -12]: must differ from camera.position \
         (no view direction)",
    );
}

// --- render ---

#[test]
fn max_bounces_is_0_to_1024() {
    for b in ["-1", "1025", "100000"] {
        assert_error(
            &edit("max_bounces = 3", &format!("max_bounces = {b}")),
            &format!("scenes/x.toml: render.max_bounces = {b}: must be in 0..=1024"),
        );
    }
    for b in [0, 1024] {
        let s = parse(
            &edit("max_bounces = 3", &format!("max_bounces = {b}")),
            FILE,
        )
        .unwrap();
        assert_eq!(s.max_bounces, b);
    }
}

#[test]
fn background_and_ambient_are_non_negative() {
    assert_error(
        &edit(
            "max_bounces = 3",
            "max_bounces = 3\nbackground = [0.1, -0.5, 0]",
        ),
        "scenes/x.toml: render.background = [0.1, -0.5, 0]: every component must be >= 0",
    );
    assert_error(
        &edit("max_bounces = 3", "max_bounces = 3\nambient = [-1, 0, 0]"),
        "scenes/x.toml: render.ambient = [-1, 0, 0]: every component must be >= 0",
    );
}

// --- lights ---

#[test]
fn light_colour_is_non_negative() {
    assert_error(
        &edit("color = [0.5, 0.25, 0.0]", "color = [0.5, 0.25, -0.01]"),
        "scenes/x.toml: light[1].color = [0.5, 0.25, -0.01]: every component must be >= 0",
    );
    // Brighter than 1 is allowed: colours are linear and unclamped.
    parse(&edit("color = [1.0, 1.0, 1.0]", "color = [10, 0, 3]"), FILE).unwrap();
}

// --- spheres ---

#[test]
fn at_least_one_sphere() {
    let text = GOOD[..GOOD.find("[[sphere]]").unwrap()].to_string();
    assert_error(
        &text,
        "scenes/x.toml: sphere: at least one [[sphere]] is required",
    );
}

#[test]
fn radius_is_positive() {
    assert_error(
        &edit("radius = 1.0", "radius = 0"),
        "scenes/x.toml: sphere[0].radius = 0: must be > 0",
    );
    assert_error(
        &edit("radius = 0.75", "radius = -0.75"),
        "scenes/x.toml: sphere[2].radius = -0.75: must be > 0",
    );
}

#[test]
fn sphere_colour_is_non_negative() {
    assert_error(
        &edit("color = [0.2, 0.2, 0.8]", "color = [-0.2, 0.2, 0.8]"),
        "scenes/x.toml: sphere[2].color = [-0.2, 0.2, 0.8]: every component must be >= 0",
    );
}

#[test]
fn alpha_is_in_0_1() {
    assert_error(
        &edit("alpha = 0.3", "alpha = -0.1"),
        "scenes/x.toml: sphere[0].alpha = -0.1: must be in [0, 1]",
    );
    assert_error(
        &edit("alpha = 1.0", "alpha = 1.5"),
        "scenes/x.toml: sphere[2].alpha = 1.5: must be in [0, 1]",
    );
}

#[test]
fn specular_is_non_negative() {
    assert_error(
        &edit("specular = 0.7", "specular = -1"),
        "scenes/x.toml: sphere[1].specular = -1: must be >= 0",
    );
}

#[test]
fn shininess_is_positive() {
    assert_error(
        &edit("shininess = 8.0", "shininess = 1e-60"),
        "scenes/x.toml: sphere[1].shininess = 1e-60: must be > 0 in f32 too (>= 1.4e-45): \
         the GPU backends render in f32",
    );
    assert_error(
        &edit("shininess = 8.0", "shininess = 0"),
        "scenes/x.toml: sphere[1].shininess = 0: must be > 0",
    );
    assert_error(
        &edit("alpha = 0.5", "alpha = 0.5\nshininess = -2"),
        "scenes/x.toml: sphere[3].shininess = -2: must be > 0",
    );
}

// --- vectors ---

#[test]
fn vectors_have_exactly_3_numbers() {
    assert_error(
        &edit("center = [0.0, 0.0, 0.0]", "center = [0.0, 0.0]"),
        "scenes/x.toml: sphere[0].center = [0, 0]: must be exactly 3 numbers, not 2",
    );
    assert_error(
        &edit("color = [1.0, 1.0, 1.0]", "color = [1.0, 1.0, 1.0, 1.0]"),
        "scenes/x.toml: light[0].color = [1, 1, 1, 1]: must be exactly 3 numbers, not 4",
    );
    assert_error(
        &edit("look_at = [0.0, 0.0, 0.0]", "look_at = []"),
        "scenes/x.toml: camera.look_at = []: must be exactly 3 numbers, not 0",
    );
}

// --- the representable range of the f32 backends (docs/spec.md) ---

/// Positions and radii up to 1e18 are accepted; past it each key is refused, naming the
/// key and the limit.
#[test]
fn positions_and_radii_past_the_f32_range_are_rejected() {
    let rule = "must be within 1e18 in absolute value: past it the f32 backends' \
                intersection overflows (docs/spec.md, \"Representable range\")";
    assert!(parse(&edit("radius = 100", "radius = 1e18"), FILE).is_ok());
    assert!(parse(
        &edit("center = [0, -101, 0]", "center = [0, -1e18, 1e18]"),
        FILE
    )
    .is_ok());
    assert_error(
        &edit("radius = 100", "radius = 1.0000001e18"),
        &format!("scenes/x.toml: sphere[3].radius = 1.0000001e18: {rule}"),
    );
    assert_error(
        &edit("radius = 100", "radius = 1e30"),
        &format!("scenes/x.toml: sphere[3].radius = 1e30: {rule}"),
    );
    assert_error(
        &edit("center = [0, -101, 0]", "center = [0, -101, 3e38]"),
        &format!("scenes/x.toml: sphere[3].center = [0, -101, 3e38]: {rule}"),
    );
    assert_error(
        &edit(
            "position = [0.0, 2.0, -12.0]",
            "position = [0.0, 2.0, -2e18]",
        ),
        &format!("scenes/x.toml: camera.position = [0, 2, -2e18]: {rule}"),
    );
    assert_error(
        &edit(
            "position = [-5.0, 3.0, -2.0]",
            "position = [1e30, 3.0, -2.0]",
        ),
        &format!("scenes/x.toml: light[1].position = [1e30, 3, -2]: {rule}"),
    );
}
