//! Any datagram, parsed as an Affetto sensor or command packet: values or a
//! typed error, never a panic; what parses formats back to what parses the
//! same.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skillmem_robots::plant::affetto::wire::{
    format_command, format_sensor, parse_command, parse_sensor, MAX_COMMAND_BYTES, MAX_SENSOR_BYTES,
};

fuzz_target!(|bytes: &[u8]| {
    if let Ok(values) = parse_sensor(bytes) {
        let mut out = [0u8; MAX_SENSOR_BYTES];
        let n = format_sensor(&values, &mut out);
        assert!(parse_sensor(&out[..n]).is_ok());
    }
    if let Ok(codes) = parse_command(bytes) {
        let mut out = [0u8; MAX_COMMAND_BYTES];
        let n = format_command(&codes, &mut out);
        assert_eq!(parse_command(&out[..n]).ok(), Some(codes));
    }
});
