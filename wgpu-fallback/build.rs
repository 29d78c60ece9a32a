//! Embeds every shaders/*.wgsl file by its name, so that a stage's module is found by the
//! registry's name for it (`shaders::Module::source`) and a new stage's file needs no line
//! of Rust to be built in.

use std::fmt::Write;
use std::path::Path;

fn main() {
    let root = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let dir = Path::new(&root).join("shaders");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|entry| entry.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
        .map(|p| {
            let stem = p.file_stem().and_then(|s| s.to_str());
            stem.expect("a file name in UTF-8").to_string()
        })
        .collect();
    names.sort();
    let mut out = String::from(
        "/// The shaders/NAME.wgsl file (NAME without .wgsl), if there is one.\n\
         pub(crate) fn wgsl_file(name: &str) -> Option<&'static str> {\n    match name {\n",
    );
    for name in &names {
        let path = dir.join(format!("{name}.wgsl"));
        writeln!(
            out,
            "        {name:?} => Some(include_str!({:?})),",
            path.display()
        )
        .expect("writing to a String");
    }
    out.push_str("        _ => None,\n    }\n}\n");
    let target =
        Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("wgsl_files.rs");
    std::fs::write(&target, out).unwrap_or_else(|e| panic!("writing {}: {e}", target.display()));
}
