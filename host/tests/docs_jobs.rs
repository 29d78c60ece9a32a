//! docs/jobs.md shows the job files CI runs (ci/jobs/: ci/slurm.sh submits the sbatch
//! files, ci/k8s-check.sh validates and runs the Kubernetes manifest) byte for byte: each
//! file is the fenced block after a `<!-- include: ci/jobs/NAME -->` line, and every file
//! of ci/jobs/ is shown, so the page and what CI runs cannot drift apart.

use std::collections::BTreeMap;

mod common;
use common::cli::root;

/// The blocks docs/jobs.md includes, by the path their marker names.
fn included(doc: &str) -> BTreeMap<String, String> {
    let mut blocks = BTreeMap::new();
    let mut lines = doc.split_inclusive('\n');
    while let Some(line) = lines.next() {
        let Some(path) = line
            .trim_end()
            .strip_prefix("<!-- include: ")
            .and_then(|r| r.strip_suffix(" -->"))
        else {
            continue;
        };
        let fence = lines.next().unwrap_or_default();
        assert!(
            fence.starts_with("```"),
            "{path}: no ``` block after its marker"
        );
        let mut body = String::new();
        for line in lines.by_ref() {
            if line.trim_end() == "```" {
                break;
            }
            body.push_str(line);
        }
        assert!(
            blocks.insert(path.to_string(), body).is_none(),
            "{path} is included twice"
        );
    }
    blocks
}

#[test]
fn docs_jobs_shows_the_job_files_ci_runs_byte_for_byte() {
    let doc = std::fs::read_to_string(root().join("docs/jobs.md")).unwrap();
    let blocks = included(&doc);
    let mut files: Vec<String> = std::fs::read_dir(root().join("ci/jobs"))
        .unwrap()
        .map(|e| format!("ci/jobs/{}", e.unwrap().file_name().to_string_lossy()))
        .collect();
    files.sort();
    assert_eq!(
        blocks.keys().cloned().collect::<Vec<_>>(),
        files,
        "every file of ci/jobs/ is included once, and nothing else"
    );
    for (path, body) in &blocks {
        let file = std::fs::read_to_string(root().join(path)).unwrap();
        assert!(
            *body == file,
            "docs/jobs.md's block of {path} differs from the file:\n--- doc\n{body}--- file\n{file}"
        );
    }
}

#[test]
fn a_changed_block_is_caught() {
    let doc = "x\n<!-- include: ci/jobs/a -->\n```sh\none\ntwo\n```\n";
    let blocks = included(doc);
    assert_eq!(blocks["ci/jobs/a"], "one\ntwo\n");
    assert_ne!(blocks["ci/jobs/a"], "one\ntwo \n");
}
