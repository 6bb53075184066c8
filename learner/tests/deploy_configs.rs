//! Every file in deploy/ parses with the loader that will read it.

use std::path::{Path, PathBuf};

use skillmem_edge::config::EdgeConfig;
use skillmem_learner::config::LearnerConfig;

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
            _ => panic!("{}: unexpected file in deploy/", path.display()),
        }
        checked += 1;
    }
    assert!(checked >= 9, "only {checked} files checked");
}
