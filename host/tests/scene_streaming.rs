//! The streamed load (a `[[sphere]]` table at a time) against the whole-file parse: the
//! same values for good scenes and the same message for bad ones, including what files
//! over 4 MiB get (they are not parsed whole again on an error).

use strata::scene::{balls, parse, parse_streamed, parse_whole, random, write::to_toml};

const FILE: &str = "x.toml";

const GOOD: &str = "# head\n[image]\nwidth = 32\nheight = 24\n\n[camera]\n\
position = [0.0, 2.0, -12.0]\nlook_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\n\
fov_y_deg = 50.0\n\n[render]\nmax_bounces = 3\n\n[[light]]\nposition = [5.0, 10.0, -5.0]\n\
color = [1.0, 1.0, 1.0]\n\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n\
color = [0.8, 0.2, 0.2]\nalpha = 0.3\n\n[[sphere]] # the second\n  center = [2, 0, 1]\n\
radius = 0.5\ncolor = [0.2, 0.8, 0.2]\nalpha = 0.0\nspecular = 0.7\n\n\
[[light]]\nposition = [-5.0, 3.0, -2.0]\ncolor = [0.5, 0.25, 0.0]\n\n\
[[sphere]]\ncenter = [-2.0, 0.0, 1.0]\nradius = 0.75\ncolor = [0.2, 0.2, 0.8]\nalpha = 1.0\n";

fn both(text: &str) -> (String, String) {
    let show = |r: Result<_, strata::scene::SceneError>| match r {
        Ok(v) => format!("{v:?}"),
        Err(e) => format!("error: {e}"),
    };
    (
        show(parse_streamed(text, FILE)),
        show(parse_whole(text, FILE)),
    )
}

#[test]
fn good_scenes_load_to_the_same_values() {
    let flake = to_toml(&balls::generate(3, true), "flake");
    let scattered = to_toml(&random::generate(500, 7), "random");
    let inline = GOOD.replace(
        "[[sphere]] # the second\n  center = [2, 0, 1]\nradius = 0.5\ncolor = [0.2, 0.8, 0.2]\n\
         alpha = 0.0\nspecular = 0.7\n",
        "",
    );
    let inline = inline.replace(
        "[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\ncolor = [0.8, 0.2, 0.2]\nalpha = 0.3\n",
        "",
    );
    // Spheres as an inline array of the head, and sphere tables before the head.
    let inline = inline.replace(
        "[[sphere]]\ncenter = [-2.0, 0.0, 1.0]\nradius = 0.75\ncolor = [0.2, 0.2, 0.8]\nalpha = 1.0\n",
        "",
    );
    let inline = format!(
        "sphere = [{{center = [1, 2, 3], radius = 1, color = [1, 1, 1], alpha = 0}}]\n{inline}"
    );
    let first = format!(
        "[[sphere]]\ncenter = [1, 2, 3]\nradius = 1\ncolor = [1, 1, 1]\nalpha = 0\n{}",
        GOOD.replace("# head\n", "")
    );
    let crlf = GOOD.replace('\n', "\r\n");
    let bom = format!("\u{feff}{GOOD}");
    for (name, text) in [
        ("good", GOOD.to_string()),
        ("flake", flake),
        ("random", scattered),
        ("inline", inline),
        ("first", first),
        ("crlf", crlf),
        ("bom", bom),
    ] {
        let (streamed, whole) = both(&text);
        assert!(!streamed.starts_with("error"), "{name}: {streamed}");
        assert_eq!(streamed, whole, "{name}");
    }
}

#[test]
fn bad_scenes_give_the_same_message() {
    let edits: &[(&str, &str)] = &[
        ("radius = 0.5", "radus = 0.5"),
        ("radius = 0.5\n", ""),
        ("alpha = 1.0", "alpha = 2"),
        ("alpha = 1.0", "alpha = true"),
        ("center = [2, 0, 1]", "center = [2, 0]"),
        ("center = [2, 0, 1]", "center = [2, \"y\", 1]"),
        (
            "center = [2, 0, 1]",
            "center = [2, 0, 1]\ncenter = [2, 0, 1]",
        ),
        ("center = [2, 0, 1]", "center = [2, 0, 1"),
        ("specular = 0.7", "specular = -1"),
        ("specular = 0.7", "specular = 0.7\nglow = 1"),
        ("max_bounces = 3", "max_bounces = 99999999999999999999"),
        ("max_bounces = 3", "max_bounces = 2000"),
        ("width = 32", "width = = 32"),
        ("width = 32", "depth = 32"),
        ("up = [0.0, 1.0, 0.0]", "up = [0, 0, 0]"),
        ("color = [0.5, 0.25, 0.0]", "color = [0.5, -1, 0.0]"),
        ("color = [0.5, 0.25, 0.0]", "colour = [0.5, 0.25, 0.0]"),
        ("[render]\nmax_bounces = 3\n", ""),
        ("[[sphere]] # the second", "[[sphere]] x"),
        ("[[sphere]] # the second", "[[sphere]]\n[[sphere]]"),
        ("# head", "# head\u{1}"),
    ];
    for (from, to) in edits {
        assert!(GOOD.contains(from), "{from:?}");
        let text = GOOD.replacen(from, to, 1);
        let (streamed, whole) = both(&text);
        assert!(whole.starts_with("error"), "{to:?}: {whole}");
        assert_eq!(streamed, whole, "{from:?} -> {to:?}");
    }
    // Where the head and the sphere tables both fail, the first error of the whole
    // file's order comes first.
    let text = GOOD.replacen("alpha = 1.0", "alpha = 2", 1).replacen(
        "max_bounces = 3",
        "max_bounces = 2000",
        1,
    );
    let (streamed, whole) = both(&text);
    assert_eq!(streamed, whole);
}

/// A `sphere` key of the head beside `[[sphere]]` tables is a duplicate key either way
/// (the streamed load words it differently).
#[test]
fn a_second_definition_of_sphere_is_refused() {
    for extra in ["[sphere.extra]\nx = 1\n", "[sphere]\nradius = 1\n"] {
        let text = format!("{GOOD}{extra}");
        let (streamed, whole) = both(&text);
        assert!(whole.starts_with("error"), "{whole}");
        assert!(streamed.starts_with("error: x.toml: sphere"), "{streamed}");
    }
    let text = format!(
        "sphere = [{{center = [1, 2, 3], radius = 1, color = [1, 1, 1], alpha = 0}}]\n{GOOD}"
    );
    let (streamed, whole) = both(&text);
    assert!(whole.contains("duplicate key"), "{whole}");
    assert!(streamed.contains("duplicate key"), "{streamed}");
}

/// A file over 4 MiB gets the streamed message: the sphere's index and the file's line.
#[test]
fn a_big_file_names_the_sphere_and_line() {
    let text = to_toml(&random::generate(40_000, 3), "big");
    assert!(text.len() > 4 << 20, "{}", text.len());
    let at = text.match_indices("[[sphere]]").nth(31_337).unwrap().0;
    let radius = at + text[at..].find("radius = ").unwrap();
    let line = text[..radius].matches('\n').count() + 1;
    let bad = format!(
        "{}radus{}",
        &text[..radius],
        &text[radius + "radius".len()..]
    );
    let e = parse(&bad, FILE).unwrap_err().to_string();
    assert!(
        e.starts_with("x.toml: sphere[31337].radus: unknown key (expected center, radius")
            && e.ends_with(&format!("(line {line})")),
        "{e}"
    );
    let bad = text.replacen("max_bounces = 3", "max_bounces = 3000", 1);
    let e = parse(&bad, FILE).unwrap_err().to_string();
    assert_eq!(e, "x.toml: render.max_bounces = 3000: must be in 0..=1024");
}
