//! Property tests: the scene loader and the PNG/PFM readers return an error or a value
//! for any input, never a panic. Inputs are arbitrary bytes and mutations of valid files
//! (so the parsers get past their first check). Case counts: proptest's default (256),
//! or PROPTEST_CASES.

use proptest::prelude::*;

const SCENE: &str = "[image]\nwidth = 4\nheight = 4\n[camera]\nposition = [0.0, 0.0, -5.0]\n\
look_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov_y_deg = 40.0\n[render]\nmax_bounces = 2\n\
[[light]]\nposition = [1.0, 2.0, -3.0]\ncolor = [1.0, 1.0, 1.0]\n\
[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\ncolor = [1.0, 0.5, 0.5]\nalpha = 0.3\n";

/// `base` with up to 8 bytes overwritten, inserted or removed.
fn mutated(base: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let n = base.len();
    prop::collection::vec((0..n, any::<u8>(), 0..3u8), 1..8).prop_map(move |edits| {
        let mut b = base.clone();
        for (at, byte, kind) in edits {
            let at = at.min(b.len().saturating_sub(1));
            match kind {
                0 if !b.is_empty() => b[at] = byte,
                1 => b.insert(at, byte),
                _ if !b.is_empty() => {
                    b.remove(at);
                }
                _ => {}
            }
        }
        b
    })
}

fn pfm(width: u32, height: u32) -> Vec<u8> {
    let mut img = strata::image_io::Image::new(width, height);
    img.set(0, 0, [0.5, 1.0, 2.0]);
    let mut out = Vec::new();
    strata::image_io::encode_pfm(&img, &mut out).unwrap();
    out
}

fn png() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.png");
    strata::image_io::write_png(&path, &strata::image_io::Image::new(3, 2)).unwrap();
    std::fs::read(path).unwrap()
}

/// Small sizes, and powers of two up to 2^31 (whose products overflow).
fn dimension() -> impl Strategy<Value = u32> {
    prop_oneof![0u32..20, (0u32..32).prop_map(|k| 1u32 << k), any::<u32>()]
}

/// Reads `bytes` as an image file (the format is chosen by its first bytes).
fn read_image(bytes: &[u8]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.img");
    std::fs::write(&path, bytes).unwrap();
    let _ = strata::image_io::read(&path);
}

/// Sizes whose byte count overflows u64 (2^31 x 2^31 x 12 wraps to exactly 0) are an
/// error, not a huge allocation (this panicked with "capacity overflow").
#[test]
fn pfm_sizes_that_overflow_are_errors() {
    for (magic, w, h) in [
        ("PF", 1u32 << 31, 1u32 << 31),
        ("Pf", 1 << 31, 1 << 31),
        ("PF", u32::MAX, u32::MAX),
        ("Pf", 1 << 16, 1 << 16),
    ] {
        let bytes = format!("{magic}\n{w} {h}\n-1\n").into_bytes();
        let err = strata::image_io::decode_pfm(&bytes).unwrap_err();
        assert!(err.contains("bytes of samples"), "{magic} {w}x{h}: {err}");
    }
}

proptest! {
    // proptest's default 256 cases in CI; PROPTEST_CASES=N for a longer search.
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn scene_loader_never_panics_on_mutations(bytes in mutated(SCENE.as_bytes().to_vec())) {
        if let Ok(text) = std::str::from_utf8(&bytes) {
            let _ = strata::scene::parse(text, "fuzz.toml");
        }
    }

    #[test]
    fn scene_loader_never_panics_on_text(text in "[\\[\\]a-z_=0-9.,\\- \n\"e]{0,200}") {
        let _ = strata::scene::parse(&text, "fuzz.toml");
    }

    #[test]
    fn pfm_decoder_never_panics(bytes in mutated(pfm(3, 2))) {
        let _ = strata::image_io::decode_pfm(&bytes);
    }

    #[test]
    fn pfm_header_never_panics(w in dimension(), h in dimension(), scale in "-?[0-9.e]{1,6}", extra in 0usize..40) {
        let mut bytes = format!("PF\n{w} {h}\n{scale}\n").into_bytes();
        bytes.extend(std::iter::repeat_n(0x3fu8, extra));
        let _ = strata::image_io::decode_pfm(&bytes);
    }

    #[test]
    fn image_reader_never_panics(bytes in prop_oneof![mutated(png()), mutated(pfm(2, 2)), prop::collection::vec(any::<u8>(), 0..64)]) {
        read_image(&bytes);
    }
}
