//! Every repository path that the code and the docs cite exists: the docs
//! stand on their own (issue 16, "Docs that stand alone").
//!
//! Scans the sources, docs and deployment files of the clone for words that
//! start with one of the top-level folders (`docs/`, `edge/`, `learner/`,
//! `shared/`, `deploy/`, `tests/`, `.ci/`) and checks that each
//! names a file or folder. Globs and placeholders (`*`, `<…>`, `{…}`) are
//! skipped, and so are paths under a folder a build, a run or the fuzzer
//! makes (`out`, `target`, `memory`, the fuzzer's corpus and artifacts).

use std::path::{Path, PathBuf};

const ROOTS: [&str; 7] = [
    "docs/", "edge/", "learner/", "shared/", "deploy/", "tests/", ".ci/",
];
const EXTENSIONS: [&str; 7] = ["rs", "md", "toml", "py", "json5", "sh", "yml"];
/// Folders a build, a run or the fuzzer makes (`tests/fuzz/corpus`, `tests/fuzz/artifacts`).
const SKIP_DIRS: [&str; 7] = [
    "target",
    "out",
    "memory",
    ".git",
    "node_modules",
    "corpus",
    "artifacts",
];

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            if !SKIP_DIRS.contains(&name.as_str()) {
                files(&p, out);
            }
        } else if p
            .extension()
            .is_some_and(|x| EXTENSIONS.contains(&x.to_string_lossy().as_ref()))
        {
            out.push(p);
        }
    }
}

fn is_path_char(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '/' | '.' | '_' | '-' | '+')
}

/// The cited paths in `text`: maximal runs of path characters that start
/// with a root folder at a word boundary, trailing dots dropped.
fn cited(text: &str) -> Vec<String> {
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let mut out = Vec::new();
    for (i, &(at, c)) in chars.iter().enumerate() {
        if i > 0 && is_path_char(chars[i - 1].1) {
            continue;
        }
        if !ROOTS.iter().any(|r| text[at..].starts_with(r)) || !is_path_char(c) {
            continue;
        }
        let end = chars[i..]
            .iter()
            .find(|(_, c)| !is_path_char(*c))
            .map_or(text.len(), |(j, _)| *j);
        let next = text[end..].chars().next();
        if matches!(next, Some('*' | '<' | '{')) {
            continue;
        }
        let p = text[at..end].trim_end_matches(['.', '-']);
        if p.split('/').any(|part| SKIP_DIRS.contains(&part)) {
            continue;
        }
        out.push(p.to_string());
    }
    out
}

#[test]
fn every_cited_repository_path_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the workspace");
    let mut all = Vec::new();
    files(root, &mut all);
    assert!(
        all.len() > 50,
        "found {} files under {}",
        all.len(),
        root.display()
    );
    let mut missing = Vec::new();
    for f in &all {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        for p in cited(&text) {
            if !root.join(&p).exists() {
                missing.push(format!(
                    "{}: {p}",
                    f.strip_prefix(root).unwrap_or(f).display()
                ));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "cited paths that do not exist:\n{}",
        missing.join("\n")
    );
}

#[test]
fn the_scanner_finds_paths_and_skips_globs() {
    assert_eq!(
        cited("see `docs/ilc.md`. and edge/robots/src/plant/affetto/ (its mod)"),
        vec!["docs/ilc.md", "edge/robots/src/plant/affetto/"]
    );
    assert!(cited("cp out/paper/*/*.png docs/figures/*").is_empty());
    assert!(cited("a redocs/x.md or learner/<figure>.csv").is_empty());
}
