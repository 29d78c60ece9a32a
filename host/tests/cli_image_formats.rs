//! Float outputs in OpenEXR beside PFM (render, assemble, compare), bit for bit, and the
//! PFM reader's refusal of files that are not exactly the image their header describes.

mod common;

use std::path::Path;

use common::cli::{ok, p, strata};
use strata::image_io::{self, Image, Outputs};

const SCENE: &str = "scenes/single.toml";

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn bits(image: &Image) -> Vec<[u32; 3]> {
    image.pixels.iter().map(|p| p.map(f32::to_bits)).collect()
}

fn assert_fails(o: &std::process::Output, cause: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(cause), "expected {cause:?} in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn exr_round_trips_every_f32_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.exr");
    // Values a render may hold and some it never should: subnormals, -0, huge, tiny,
    // infinities, and a spread of bit patterns from a fixed linear congruence.
    let mut special = vec![
        0.0f32,
        -0.0,
        f32::MIN_POSITIVE,
        f32::MIN_POSITIVE / 7.0,
        f32::MAX,
        -f32::MAX,
        f32::INFINITY,
        f32::NEG_INFINITY,
        1.0 / 255.0,
        0.5 + f32::EPSILON,
    ];
    let mut x = 0x1234_5678u32;
    while special.len() < 37 * 23 * 3 {
        x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let v = f32::from_bits(x);
        if !v.is_nan() {
            special.push(v);
        }
    }
    let image = Image {
        width: 37,
        height: 23,
        pixels: special
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
    };
    Outputs::prepare(&[(path.as_path(), None)], &[])
        .unwrap()
        .commit(&image)
        .unwrap();
    assert!(std::fs::read(&path)
        .unwrap()
        .starts_with(&[0x76, 0x2f, 0x31, 0x01]));
    let back = image_io::read(&path).unwrap();
    assert_eq!((back.width, back.height), (37, 23));
    assert_eq!(bits(&back), bits(&image));
}

#[test]
fn render_writes_exr_by_extension_the_same_floats_as_pfm() {
    let dir = tempfile::tempdir().unwrap();
    let (exr, pfm, png) = (
        dir.path().join("x.exr"),
        dir.path().join("x.pfm"),
        dir.path().join("x.png"),
    );
    ok(&strata(&[
        "render",
        SCENE,
        "--backend",
        "cpu",
        "-o",
        p(&exr),
        "--float-out",
        p(&pfm),
    ]));
    let (from_exr, from_pfm) = (image_io::read(&exr).unwrap(), image_io::read(&pfm).unwrap());
    assert_eq!(bits(&from_exr), bits(&from_pfm));
    // --float-out takes .exr too.
    let exr2 = dir.path().join("y.exr");
    ok(&strata(&[
        "render",
        SCENE,
        "--backend",
        "cpu",
        "-o",
        p(&png),
        "--float-out",
        p(&exr2),
    ]));
    assert_eq!(bits(&image_io::read(&exr2).unwrap()), bits(&from_pfm));
    // compare reads it: the same floats.
    let o = strata(&[
        "compare",
        p(&exr),
        p(&pfm),
        "--min-within",
        "1",
        "--max-abs",
        "0",
    ]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("max abs 0.000e0"));
    // A file with the magic and nothing sound after it is a clear error.
    let bad = dir.path().join("bad.exr");
    std::fs::write(&bad, [0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0, b'x']).unwrap();
    assert_fails(&strata(&["compare", p(&bad), p(&pfm)]), "bad.exr: OpenEXR:");
}

fn tiles(dir: &Path) -> Vec<String> {
    (0..2)
        .map(|i| {
            let t = dir.join(format!("t{i}.pfm"));
            ok(&strata(&[
                "render",
                SCENE,
                "--backend",
                "cpu",
                "--tile",
                &format!("{i}/2"),
                "-o",
                p(&t),
            ]));
            p(&t).to_string()
        })
        .collect()
}

#[test]
fn assemble_writes_exr_and_refuses_a_tile_with_trailing_data() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole.pfm");
    ok(&strata(&[
        "render",
        SCENE,
        "--backend",
        "cpu",
        "-o",
        p(&whole),
    ]));
    let tiles = tiles(dir.path());
    let (out, float) = (dir.path().join("out.exr"), dir.path().join("f.exr"));
    let mut args = vec!["assemble"];
    args.extend(tiles.iter().map(String::as_str));
    args.extend(["-o", p(&out), "--float-out", p(&float)]);
    ok(&strata(&args));
    let expect = bits(&image_io::read(&whole).unwrap());
    assert_eq!(bits(&image_io::read(&out).unwrap()), expect);
    assert_eq!(bits(&image_io::read(&float).unwrap()), expect);

    // Bytes appended to a tile, and its sidecar rewritten to match them, so that only
    // the PFM reader stands between them and the image.
    let t0 = Path::new(&tiles[0]);
    let mut data = std::fs::read(t0).unwrap();
    data.extend_from_slice(b"\n# trailing\n");
    std::fs::write(t0, &data).unwrap();
    let side = format!("{}.json", tiles[0]);
    let mut record: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&side).unwrap()).unwrap();
    record["data_bytes"] = data.len().into();
    record["data_crc32"] = crc32fast::hash(&data).into();
    std::fs::write(&side, serde_json::to_vec(&record).unwrap()).unwrap();
    let out2 = dir.path().join("out2.png");
    let mut args = vec!["assemble"];
    args.extend(tiles.iter().map(String::as_str));
    args.extend(["-o", p(&out2)]);
    let o = strata(&args);
    assert_fails(&o, "12 bytes after the");
    assert!(stderr(&o).contains("t0.pfm"), "{}", stderr(&o));
    assert!(!out2.exists());
    // compare refuses it the same way.
    assert_fails(
        &strata(&["compare", &tiles[0], &tiles[0]]),
        "12 bytes after the",
    );
}
