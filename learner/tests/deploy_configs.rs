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
            Some("json") if name == "skillmem.json" => check_layout(path),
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

/// The channels the view and the recordings have for an edge `edge-1`, by
/// topic, each with its schema's fields ([`skillmem_lab::channels`]).
fn channels() -> std::collections::BTreeMap<String, Vec<String>> {
    use skillmem_lab::channels as c;
    let fields = |(_, schema): (&str, Vec<u8>)| -> Vec<String> {
        let v: serde_json::Value = serde_json::from_slice(&schema).expect("a JSON schema");
        v["properties"]
            .as_object()
            .expect("properties")
            .keys()
            .cloned()
            .collect()
    };
    let mut out = std::collections::BTreeMap::new();
    for s in c::SIGNALS {
        out.insert(format!("/edge-1/{s}"), fields(c::signal_schema()));
    }
    out.insert("/edge-1/status".into(), fields(c::status_schema()));
    out.insert("/edge-1/timing".into(), fields(c::timing_schema()));
    out.insert(c::TASK_TOPIC.into(), fields(c::task_schema()));
    out.insert(
        "/learner/rollout".into(),
        fields(c::rollout_progress_schema()),
    );
    out.insert("/learner/test".into(), fields(c::test_progress_schema()));
    out.insert("/learner/model".into(), fields(c::model_schema()));
    out
}

/// Every message path of the Foxglove layout names a channel and a field
/// of its schema.
fn check_layout(path: &Path) {
    let text = std::fs::read_to_string(path).expect("read");
    let layout: serde_json::Value = serde_json::from_str(&text).expect("the layout is JSON");
    let known = channels();
    let mut paths = Vec::new();
    fn walk(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, v) in m {
                    match (k.as_str(), v) {
                        ("value" | "topicPath", serde_json::Value::String(s)) => {
                            out.push(s.clone())
                        }
                        _ => walk(v, out),
                    }
                }
            }
            serde_json::Value::Array(a) => a.iter().for_each(|v| walk(v, out)),
            _ => {}
        }
    }
    walk(&layout["configById"], &mut paths);
    assert!(paths.len() >= 10, "{paths:?}");
    for p in &paths {
        let (topic, field) = p.split_once('.').unwrap_or((p.as_str(), ""));
        let fields = known
            .get(topic)
            .unwrap_or_else(|| panic!("{}: {p} names no channel", path.display()));
        let field = field.split(['[', '.']).next().unwrap_or_default();
        assert!(
            field.is_empty() || fields.iter().any(|f| f == field),
            "{}: {p}: no field {field} in {topic}'s schema {fields:?}",
            path.display()
        );
    }
}
