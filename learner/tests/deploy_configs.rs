//! Every file in deploy/ parses with the loader that will read it (scripts:
//! run by the tests that use them).

use std::path::{Path, PathBuf};

use skillmem_edge::config::EdgeConfig;
use skillmem_lab::config::LearnerConfig;

fn deploy() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy")
}

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("deploy/ exists") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            files(&path, out);
        } else {
            out.push(path);
        }
    }
}

#[test]
fn every_file_in_deploy_parses() {
    let mut all = Vec::new();
    files(&deploy(), &mut all);
    let mut checked = 0;
    for path in &all {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        match path.extension().and_then(|e| e.to_str()) {
            Some("toml") if name.starts_with("edge") => {
                EdgeConfig::load(path).unwrap_or_else(|e| panic!("{e}"));
            }
            Some("toml") if name.starts_with("learner") => {
                LearnerConfig::load(path).unwrap_or_else(|e| panic!("{e}"));
            }
            Some("toml") => panic!("{}: no loader for this TOML file", path.display()),
            Some("json5") => {
                skillmem_transport::validate_config_file(path).unwrap_or_else(|e| panic!("{e}"))
            }
            Some("service") => {
                let unit = std::fs::read_to_string(path).expect("read");
                let exec = unit
                    .lines()
                    .find_map(|l| l.strip_prefix("ExecStart="))
                    .unwrap_or_else(|| panic!("{}: no ExecStart", path.display()));
                let ok = exec.contains("skillmem-edge run --config")
                    || exec.contains("skillmem-learner serve --config");
                assert!(ok, "{}: unexpected ExecStart {exec}", path.display());
            }
            Some("md") => continue,
            // Scripts run by the tests that use them (router_acl.rs runs
            // the lab-CA script); here: a shell script with its shebang.
            Some("sh") => {
                let text = std::fs::read_to_string(path).expect("read");
                assert!(
                    text.starts_with("#!/usr/bin/env bash\nset")
                        || text.starts_with("#!/usr/bin/env bash\n#"),
                    "{}: not a bash script",
                    path.display()
                );
            }
            _ => panic!("{}: unexpected file in deploy/", path.display()),
        }
        checked += 1;
    }
    assert!(checked >= 9, "only {checked} files checked");
}
