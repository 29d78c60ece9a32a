//! What strata prints, read as a user reads it: counts take the number of their noun,
//! bench row names are short, a report lists each machine once.

mod common;
use common::cli::{ok, p, strata};

#[test]
fn counts_of_one_are_singular() {
    let dir = tempfile::tempdir().unwrap();
    let o = strata(&[
        "bench",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--renders",
        "1",
        "--bounces",
        "1",
    ]);
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("1 sphere, 1 light, 1 bounce; 1 render after"),
        "{out}"
    );
    let png = dir.path().join("x.png");
    let o = strata(&[
        "render",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--bounces",
        "0",
        "--plan",
        "-o",
        p(&png),
    ]);
    let err = ok(&o);
    assert!(err.contains("1 layer < "), "{err}");
    assert!(err.contains("the 1 layer traced"), "{err}");
    for wrong in ["1 layers", "1 bounces", "1 spheres", "1 lights", "all 1 "] {
        assert!(!err.contains(wrong), "{wrong:?} in {err}");
    }
}

#[test]
fn bench_names_a_tolerance_briefly() {
    let o = strata(&[
        "bench",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--renders",
        "1",
        "--tolerance",
        "0.00196078431372549",
    ]);
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("/tol1.961e-3/"), "{out}");
    assert!(!out.contains("1.96078"), "{out}");
}

#[test]
fn report_lists_a_host_once_with_its_cards() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    ok(&strata(&[
        "bench",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--renders",
        "1",
        "--json",
        p(&json),
    ]));
    // The same host's rows on a GPU beside its CPU rows, as `--backend cpu,wgpu` gives.
    let mut rows: Vec<serde_json::Value> =
        serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let mut gpu = rows.last().unwrap().clone();
    gpu["config"] = "wgpu/naive/split/f32/b1".into();
    gpu["machine"]["card"] = "Test GPU".into();
    rows.push(gpu);
    std::fs::write(&json, serde_json::to_vec(&rows).unwrap()).unwrap();
    let out = dir.path().join("report");
    ok(&strata(&["report", p(&json), "-o", p(&out)]));
    let page = std::fs::read_to_string(out.join("benchmarks.md")).unwrap();
    let list: Vec<&str> = page
        .split("Measured on:")
        .nth(1)
        .unwrap()
        .lines()
        .skip_while(|l| l.is_empty())
        .take_while(|l| l.starts_with("- ") || l.starts_with("  - "))
        .collect();
    let hosts: Vec<&&str> = list.iter().filter(|l| l.starts_with("- ")).collect();
    assert_eq!(hosts.len(), 1, "{list:?}");
    assert!(hosts[0].starts_with("- CPU: "), "{list:?}");
    assert_eq!(list[1..], ["  - Test GPU"], "{list:?}");
}

#[test]
fn one_thread_one_node_one_sphere_read_as_one() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_strata"))
            .args(args)
            .current_dir(common::cli::root())
            .env("RAYON_NUM_THREADS", "1")
            .output()
            .unwrap()
    };
    let o = run(&["info", "scenes/single.toml"]);
    let info = String::from_utf8_lossy(&o.stdout).to_string() + &ok(&o);
    assert!(info.contains("1 node, 1 leaf, depth 0"), "{info}");
    assert!(info.contains("on 1 thread\n"), "{info}");
    let png = dir.path().join("x.png");
    let o = run(&[
        "render",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--layout",
        "auto",
        "-o",
        p(&png),
    ]);
    let err = ok(&o);
    assert!(err.contains("(1 sphere < "), "{err}");
    assert!(err.contains("f32, 1 thread)"), "{err}");
}
