//! A build without the `tls` feature refuses a `tls/` endpoint up front, naming
//! the field and the fix (no session is opened, no port bound).

#![cfg(not(feature = "tls"))]

use skillmem_transport::{Node, TransportError, ZenohConfig};

#[test]
fn tls_endpoint_without_the_feature_names_field_and_fix() {
    let mut config = ZenohConfig::loopback(17590, &[]);
    config.connect = vec!["tls/127.0.0.1:17591".to_string()];
    let Err(err) = Node::open(&config) else {
        panic!("a tls/ endpoint opened without the tls feature");
    };
    assert!(matches!(err, TransportError::Config { .. }), "{err}");
    let text = err.to_string();
    assert!(text.contains("connect/endpoints"), "{text}");
    assert!(text.contains("--features tls"), "{text}");
}

#[test]
fn tcp_endpoints_are_not_refused_by_the_gate() {
    // Port 0: the OS picks one, so the test cannot clash with another.
    let config = ZenohConfig::loopback(0, &[]);
    let node = Node::open(&config).expect("tcp loopback session");
    node.close().expect("close");
}

#[test]
fn the_router_deployment_config_needs_the_tls_build() {
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/zenoh/client.json5");
    let config = ZenohConfig {
        config_file: Some(file),
        mode: skillmem_transport::ZenohMode::Client,
        listen: vec![],
        connect: vec![],
        multicast_scouting: false,
    };
    let Err(err) = Node::open(&config) else {
        panic!("deploy/zenoh/client.json5 opened without the tls feature");
    };
    assert!(err.to_string().contains("--features tls"), "{err}");
}
