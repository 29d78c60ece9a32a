//! The output guard's transactions (host/src/outputs.rs): a set of files is written
//! whole or not at all, whichever file of it fails and whenever.

use strata::image_io::ImageError;
use strata::outputs::{io_err, OutputSet};

fn names(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

#[test]
fn a_failure_writing_the_second_file_leaves_neither() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("t0.pfm");
    let b = dir.path().join("t0.pfm.json");
    let set = OutputSet::prepare(&[&a, &b], &[]).unwrap();
    // As a full disk fails the sidecar's write.
    let e = set
        .commit_with(|i, path, w| {
            if i == 0 {
                w.write_all(b"tile").map_err(io_err(path))
            } else {
                Err(io_err(path)(std::io::Error::from_raw_os_error(
                    libc::ENOSPC,
                )))
            }
        })
        .unwrap_err();
    assert!(matches!(e, ImageError::Io { .. }), "{e}");
    assert!(e.to_string().contains("t0.pfm.json"), "{e}");
    assert_eq!(names(dir.path()), Vec::<String>::new());
}

#[test]
fn a_failure_renaming_the_second_file_takes_the_first_back() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("t0.pfm");
    let b = dir.path().join("t0.pfm.json");
    let set = OutputSet::prepare(&[&a, &b], &[]).unwrap();
    // The second name taken by a non-empty directory after the check: its rename fails.
    std::fs::create_dir(&b).unwrap();
    std::fs::write(b.join("x"), b"").unwrap();
    let e = set
        .commit_with(|_, path, w| w.write_all(b"data").map_err(io_err(path)))
        .unwrap_err();
    assert!(e.to_string().contains("t0.pfm.json"), "{e}");
    assert!(!a.exists(), "the first file was left without the second");
    assert_eq!(names(dir.path()), vec!["t0.pfm.json".to_string()]);
}

#[test]
fn a_complete_set_replaces_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.txt");
    let b = dir.path().join("b.txt");
    std::fs::write(&a, b"old").unwrap();
    let set = OutputSet::prepare(&[&a, &b], &[]).unwrap();
    set.commit_with(|i, path, w| write!(w, "new {i}").map_err(io_err(path)))
        .unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), b"new 0");
    assert_eq!(std::fs::read(&b).unwrap(), b"new 1");
    assert_eq!(names(dir.path()), vec!["a.txt", "b.txt"]);
}

#[test]
fn an_input_is_refused_through_any_link() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.toml");
    std::fs::write(&input, b"scene").unwrap();
    let sym = dir.path().join("sym.json");
    std::os::unix::fs::symlink(&input, &sym).unwrap();
    let hard = dir.path().join("hard.json");
    std::fs::hard_link(&input, &hard).unwrap();
    let dotted = dir.path().join(".").join("in.toml");
    for out in [&input, &sym, &hard, &dotted] {
        let e = match OutputSet::prepare(&[out.as_path()], &[input.as_path()]) {
            Ok(_) => panic!("{} was accepted", out.display()),
            Err(e) => e.to_string(),
        };
        assert!(e.contains("is the input"), "{e}");
        assert!(e.contains(&input.display().to_string()), "{e}");
    }
    assert_eq!(std::fs::read(&input).unwrap(), b"scene");
}
