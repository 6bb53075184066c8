//! The router deployment's access control (`deploy/zenoh/router.json5`,
//! its rules, subjects' roles and policies as shipped), tested twice:
//!
//! * with user/password identities on TCP (every build): the file's
//!   certificate subjects become usernames;
//! * as shipped, mTLS with certificates from `deploy/tls/make-lab-ca.sh`
//!   and `deploy/zenoh/client.json5` (`--features tls`; `.ci/run` runs it).
//!
//! In both:
//! * a client without credentials, or with a wrong password, is refused;
//! * the authorised flows work: a learner and an edge, clients of the
//!   router, train together;
//! * an authenticated *edge* identity that publishes a command or a model
//!   version — even one that copies the live session, which the edge's own
//!   checks cannot tell from the real one — gets nothing applied: the router
//!   drops it (zenoh reports no error to the sender), so the test asserts on
//!   what the victim edge did not do.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use skillmem_lab::service::learner::LearnerService;
use skillmem_lab::service::session::train;
use skillmem_lab::skills::arm2::arm2_spec;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::Theta;
use skillmem_shared::keys;
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{
    EdgeStatus, LoopTiming, NodeId, RolloutCommand, RolloutId, RolloutOutcome, RolloutReport,
};
use skillmem_shared::task::Task;
use skillmem_transport::{Node, Qos, ZenohConfig, ZenohMode};

mod common;

const PORT: u16 = 17_670;
#[cfg(feature = "tls")]
const TLS_PORT: u16 = 17_671;

fn deploy(file: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../deploy")
        .join(file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(
        text.matches(from).count(),
        1,
        "deploy/zenoh/router.json5 no longer has {from:?}: update this test"
    );
    text.replace(from, to)
}

/// The deploy router, on loopback TCP with user/password identities.
fn router_config(dir: &Path) -> PathBuf {
    let mut text = deploy("zenoh/router.json5");
    text = replace_once(
        &text,
        r#"endpoints: ["tls/0.0.0.0:7447"]"#,
        &format!(r#"endpoints: ["tcp/127.0.0.1:{PORT}"]"#),
    );
    let creds = dir.join("credentials.txt");
    std::fs::write(
        &creds,
        "learner-1:learner-pw\nedge-1:edge1-pw\nedge-2:edge2-pw\n",
    )
    .expect("credentials");
    text = replace_once(
        &text,
        "transport: {",
        &format!(
            "transport: {{\n    auth: {{ usrpwd: {{ dictionary_file: {:?} }} }},",
            creds.display().to_string()
        ),
    );
    for edge in ["edge-1", "edge-2"] {
        text = replace_once(
            &text,
            &format!(r#"cert_common_names: ["{edge}.skillmem.lan"]"#),
            &format!(r#"usernames: ["{edge}"]"#),
        );
    }
    text = replace_once(
        &text,
        r#"cert_common_names: ["learner-1.skillmem.lan"]"#,
        r#"usernames: ["learner-1"]"#,
    );
    let path = dir.join("router.json5");
    std::fs::write(&path, text).expect("router config");
    path
}

/// A client of the TCP router as `user` (no credentials with `None`).
fn client_config(dir: &Path, name: &str, user: Option<(&str, &str)>) -> PathBuf {
    let auth = user.map_or(String::new(), |(u, p)| {
        format!(r#"auth: {{ usrpwd: {{ user: "{u}", password: "{p}" }} }},"#)
    });
    let text = format!(
        r#"{{ mode: "client",
             connect: {{ endpoints: ["tcp/127.0.0.1:{PORT}"], timeout_ms: 3000, exit_on_failure: true }},
             scouting: {{ multicast: {{ enabled: false }} }},
             transport: {{ {auth} }} }}"#
    );
    let path = dir.join(format!("{name}.json5"));
    std::fs::write(&path, text).expect("client config");
    path
}

fn open(file: PathBuf, mode: ZenohMode) -> Result<Node, skillmem_transport::TransportError> {
    Node::open(&ZenohConfig {
        config_file: Some(file),
        mode,
        listen: Vec::new(),
        connect: Vec::new(),
        multicast_scouting: false,
    })
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skillmem-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    dir
}

#[test]
fn only_the_learner_commands_edges_through_the_router() {
    let dir = temp_dir("acl");
    let _router = open(router_config(&dir), ZenohMode::Router).expect("the router starts");
    // No credentials, or a wrong password: no session.
    assert!(open(client_config(&dir, "anonymous", None), ZenohMode::Client).is_err());
    assert!(open(
        client_config(&dir, "liar", Some(("learner-1", "guess"))),
        ZenohMode::Client
    )
    .is_err());
    exercise(
        &dir,
        client_config(&dir, "learner", Some(("learner-1", "learner-pw"))),
        client_config(&dir, "edge-1", Some(("edge-1", "edge1-pw"))),
        client_config(&dir, "edge-2", Some(("edge-2", "edge2-pw"))),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The shipped mTLS deployment: certificates from the lab-CA script, the
/// router and client files with only paths and ports changed.
#[cfg(feature = "tls")]
#[test]
fn only_the_learner_commands_edges_through_the_mtls_router() {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .try_init();
    let dir = temp_dir("mtls");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/tls/make-lab-ca.sh");
    let made = std::process::Command::new("bash")
        .arg(&script)
        .arg(dir.join("tls"))
        .status()
        .expect("the lab-CA script runs");
    assert!(made.success());
    let tls = |f: &str| dir.join("tls").join(f).display().to_string();
    let mut router = deploy("zenoh/router.json5");
    router = replace_once(
        &router,
        r#"endpoints: ["tls/0.0.0.0:7447"]"#,
        &format!(r#"endpoints: ["tls/127.0.0.1:{TLS_PORT}"]"#),
    );
    for (from, to) in [
        ("/etc/skillmem/tls/ca.pem", tls("ca.pem")),
        ("/etc/skillmem/tls/router.key", tls("router.key")),
        ("/etc/skillmem/tls/router.pem", tls("router.pem")),
    ] {
        router = replace_once(&router, from, &to);
    }
    let router_path = dir.join("router.json5");
    std::fs::write(&router_path, router).expect("router config");
    let _router = open(router_path, ZenohMode::Router).expect("the mTLS router starts");
    let client = |name: &str, cert: Option<&str>| {
        // The shipped file; a bounded connect, so that a refused client fails.
        let mut text = replace_once(
            &deploy("zenoh/client.json5"),
            r#"connect: { endpoints: ["tls/router.skillmem.lan:7447"] }"#,
            &format!(
                r#"connect: {{ endpoints: ["tls/127.0.0.1:{TLS_PORT}"], timeout_ms: 5000, exit_on_failure: true }}"#
            ),
        );
        text = replace_once(&text, "/etc/skillmem/tls/ca.pem", &tls("ca.pem"));
        match cert {
            Some(c) => {
                text = replace_once(
                    &text,
                    "/etc/skillmem/tls/node.key",
                    &tls(&format!("{c}.key")),
                );
                text = replace_once(
                    &text,
                    "/etc/skillmem/tls/node.pem",
                    &tls(&format!("{c}.pem")),
                );
            }
            None => {
                // No client certificate at all.
                text = text
                    .lines()
                    .filter(|l| {
                        !l.contains("connect_private_key") && !l.contains("connect_certificate")
                    })
                    .collect::<Vec<_>>()
                    .join("\n");
            }
        }
        let path = dir.join(format!("{name}.json5"));
        std::fs::write(&path, text).expect("client config");
        path
    };
    assert!(
        open(client("anonymous", None), ZenohMode::Client).is_err(),
        "a client without a certificate is refused"
    );
    exercise(
        &dir,
        client("learner", Some("learner-1")),
        client("edge-1", Some("edge-1")),
        client("edge-2", Some("edge-2")),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// With a router up at the configs' address: the authorised flows work,
/// and edge-2 (an edge identity) commands nothing and publishes no model.
fn exercise(dir: &Path, learner: PathBuf, edge_zenoh: PathBuf, evil_zenoh: PathBuf) {
    let learner_node = open(learner, ZenohMode::Client).expect("the learner connects");
    let service = LearnerService::start(
        Arc::new(learner_node),
        arm2_spec(3),
        NodeId::new("learner-1").expect("valid"),
        Duration::from_secs(60),
    )
    .expect("service");
    let _edge = common::EdgeChild::start(
        dir,
        "edge-1",
        &format!(
            "config_file = {:?}\nmode = \"client\"",
            edge_zenoh.display().to_string()
        ),
    );
    let edge_id = NodeId::new("edge-1").expect("valid");
    {
        let live = service.link().wait_for_edges(1, Duration::from_secs(30));
        assert_eq!(
            live,
            vec![edge_id.clone()],
            "the edge joins through the router"
        );
        service.greet_new_edges(Duration::ZERO);
        let task = |i: usize| Task(vec![ShapeFamily::shape_of_index(1 + 31 * i), 1.0]);
        train(&service, vec![task(0)], &live, &|_, _| {}, None).expect("authorised flows work");
        let status = |ready: &dyn Fn(&EdgeStatus) -> bool| {
            common::wait_status(service.link().node(), "arm2", &edge_id, ready)
                .expect("edge status through the router")
        };
        let before = status(&|s| s.model_version == 1);

        // An authenticated edge identity turns hostile.
        let evil = open(evil_zenoh, ZenohMode::Client).expect("edge-2 connects");
        let skill = NodeId::new("arm2").expect("valid");
        let real: ElmModel = evil
            .query(&keys::model_latest(&skill), &(), Duration::from_secs(3))
            .expect("query")
            .into_iter()
            .flatten()
            .next()
            .expect("edges may fetch the latest model");
        // The forgery the edge alone cannot tell: the live session, valid β.
        let mut forged = real.clone();
        forged.version = 1 << 62;
        let models = evil
            .publisher(&keys::model(&skill), Qos::Reliable)
            .expect("publisher");
        let commands = evil
            .publisher(&keys::rollout_command(&skill, &edge_id), Qos::Reliable)
            .expect("publisher");
        let spec = arm2_spec(3);
        for seq in 0..3 {
            let _ = models.put(&forged);
            let _ = commands.put(&RolloutCommand {
                id: RolloutId { session: 7, seq },
                task: task(1),
                theta: Theta::zeros(2, spec.dmp.params_per_dof()),
                dmp: spec.dmp.clone(),
            });
        }
        // It would impersonate edge-1 towards the learner: watch edge-1's
        // commands (to answer them first) and put reports on edge-1's key.
        // One report on its own key is the control: that one arrives.
        let seen = Arc::new(AtomicU64::new(0));
        let _watch = {
            let seen = seen.clone();
            evil.subscribe(&keys::rollout_command(&skill, &edge_id), move |_| {
                seen.fetch_add(1, Ordering::Relaxed);
            })
            .expect("subscribe")
        };
        let edge_2 = NodeId::new("edge-2").expect("valid");
        let report = |edge: &NodeId, seq| RolloutReport {
            id: RolloutId { session: 7, seq },
            edge: edge.clone(),
            model_version: 0,
            outcome: RolloutOutcome::Failed("forged".into()),
            timing: LoopTiming::default(),
        };
        let as_edge_1 = evil
            .publisher(&keys::rollout_report(&skill, &edge_id), Qos::Reliable)
            .expect("publisher");
        let own = evil
            .publisher(&keys::rollout_report(&skill, &edge_2), Qos::Reliable)
            .expect("publisher");
        // A put before the client knows the learner's subscriber is not sent.
        assert!(own
            .wait_matching(Duration::from_secs(10))
            .expect("matching"));
        let _ = as_edge_1.wait_matching(Duration::from_secs(2));
        for seq in 0..3 {
            let _ = as_edge_1.put(&report(&edge_id, seq));
        }
        // The learner's next version still arrives, and is the one held.
        train(&service, vec![task(2)], &live, &|_, _| {}, None).expect("session");
        let after = status(&|s| s.model_version >= 2);
        assert_eq!(after.model_version, 2, "the forged version was not applied");
        let learner_rollouts = service.link().rollouts_per_edge()[&edge_id];
        assert_eq!(
            after.rollouts, learner_rollouts,
            "edge-2's commands ran nothing ({} before)",
            before.rollouts
        );
        assert_eq!(
            seen.load(Ordering::Relaxed),
            0,
            "edge-2 saw none of edge-1's commands"
        );
        // edge-2's report on its own key reaches the learner (which counts it
        // unsolicited); edge-1's forged ones, sent before it on the same
        // session, do not. One put now and then until the first arrives: a
        // put right after the router's route appears was lost in about one
        // run of four here; each later put adds at most one to the count.
        let unsolicited = || service.link().rejected().get("unsolicited").copied();
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        let mut sent = 0;
        while unsolicited().is_none() && std::time::Instant::now() < deadline {
            let _ = own.put(&report(&edge_2, 9 + sent));
            sent += 1;
            std::thread::sleep(Duration::from_millis(500));
        }
        std::thread::sleep(Duration::from_millis(300));
        let counted = unsolicited().unwrap_or(0);
        assert!(
            (1..=sent).contains(&counted) && counted < 3 + 1,
            "only edge-2's reports on its own key reached the learner ({counted} counted, {sent} sent): {:?}",
            service.link().rejected()
        );
    }
}
