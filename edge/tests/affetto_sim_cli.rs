//! `skillmem-edge affetto-sim` against an independent UDP client (plain
//! `std::net`, none of skillmem's protocol code): command packets in,
//! 18-value sensor packets out at 100 Hz, garbage counted and ignored, and
//! the valves vented by the robot's own watchdog when the commands stop.

use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_plain_udp_client_gets_sensor_packets_at_100_hz_and_garbage_is_counted() {
    let (robot_port, client_port) = (17_580u16, 17_581u16);
    let client = UdpSocket::bind(("127.0.0.1", client_port)).expect("client socket");
    client
        .set_read_timeout(Some(Duration::from_millis(100)))
        .expect("timeout");
    let child = Command::new(env!("CARGO_BIN_EXE_skillmem-edge"))
        .args(["affetto-sim", "--robot-port", &robot_port.to_string()])
        .args(["--controller", &format!("127.0.0.1:{client_port}")])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("affetto-sim starts");
    let robot = ("127.0.0.1", robot_port);
    // The first packet tells that the robot is up.
    let mut buf = [0u8; 2048];
    let deadline = Instant::now() + Duration::from_secs(10);
    while client.recv_from(&mut buf).is_err() {
        assert!(Instant::now() < deadline, "no sensor packet within 10 s");
    }
    for junk in [
        &b"hello robot"[..],
        b"1 2 3",
        &[0xc3, 0x28, 0xff],
        b"0 0 0 0 0 0 0 0 0 0 0 999",
    ] {
        client.send_to(junk, robot).expect("send");
    }
    let command = ["150"; 12].join(" ");
    let (start, mut packets, mut commands) = (Instant::now(), 0, 0);
    // Mean chamber pressure: the highest while commanded, the last.
    let (mut peak_kpa, mut last_kpa) = (0.0f64, 0.0);
    while start.elapsed() < Duration::from_secs(3) {
        if commands < 60 {
            client.send_to(command.as_bytes(), robot).expect("send");
            commands += 1;
        }
        if let Ok((n, _)) = client.recv_from(&mut buf) {
            let text = std::str::from_utf8(&buf[..n]).expect("ASCII");
            let values: Vec<f64> = text
                .split_whitespace()
                .map(|w| w.parse().expect("a number"))
                .collect();
            assert_eq!(values.len(), 18, "{text}");
            // Pressures in kPa within the valve range (with noise).
            for j in 0..6 {
                for p in [values[3 * j + 1], values[3 * j + 2]] {
                    assert!((-20.0..=620.0).contains(&p), "{text}");
                }
            }
            last_kpa = (0..6)
                .map(|j| values[3 * j + 1] + values[3 * j + 2])
                .sum::<f64>()
                / 12.0;
            peak_kpa = peak_kpa.max(last_kpa);
            packets += 1;
        }
    }
    let rate = packets as f64 / start.elapsed().as_secs_f64();
    assert!((85.0..=115.0).contains(&rate), "{rate} packets/s");
    // Commanded to code 150 (≈ 350 kPa), then silent for over 2 s: the
    // watchdog (200 ms by default) vented every chamber.
    assert!(peak_kpa > 200.0, "peak {peak_kpa} kPa");
    assert!(last_kpa < 30.0, "{last_kpa} kPa after the commands stopped");
    // SIGTERM: it stops and prints its counters.
    let pid = child.id().to_string();
    let status = Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("exits");
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("counters as JSON");
    assert_eq!(json["malformed"], 4, "{json}");
    assert_eq!(json["watchdog_vents"], 1, "{json}");
    assert!(json["commands"].as_u64().is_some_and(|c| c >= 55), "{json}");
}
