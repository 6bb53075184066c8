//! Whatever reaches a feedback controller — a feed-forward from absurd ILC
//! gains (±1e300), an infinity, a NaN, wild references and sensor readings —
//! the commands it writes for the plant are finite and within the
//! actuators' limits (arm2: ±60 N·m; Affetto: 0–600 kPa per chamber).

use proptest::prelude::*;
use skillmem_robots::control::pid::{Pid, PidGains};
use skillmem_robots::control::pidf::{PidfController, PidfGains, COMMAND_MAX_KPA};
use skillmem_robots::control::FeedbackController;
use skillmem_robots::plant::Sensed;

/// Ordinary values, absurd ones, and the non-finite ones.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0f64..100.0,
        2 => prop_oneof![-1e300f64..-1e6, 1e6f64..1e300],
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arm2_torques_stay_within_the_limit(
        ticks in proptest::collection::vec(proptest::collection::vec(wild(), 8), 1..40),
    ) {
        let gains = PidGains::arm2_default();
        let limit = gains.iter().map(|g| g.limit).fold(0.0, f64::max);
        let mut pid = Pid::new(gains.to_vec(), 1e-3);
        pid.reset(&[0.0, 0.0]);
        let mut sensed = Sensed::new(2);
        let (mut u_fb, mut out) = ([0.0; 2], [0.0; 2]);
        for v in &ticks {
            sensed.q.copy_from_slice(&v[4..6]);
            sensed.dq.copy_from_slice(&v[6..8]);
            pid.command(&v[0..2], &v[2..4], &sensed, &v[2..4], &mut u_fb, &mut out);
            for u in out {
                prop_assert!(u.is_finite() && u.abs() <= limit, "{u} from {v:?}");
            }
        }
    }

    #[test]
    fn affetto_valve_commands_stay_within_the_supply(
        ticks in proptest::collection::vec(proptest::collection::vec(wild(), 30), 1..40),
    ) {
        let mut pidf = PidfController::new(PidfGains::default(), 1.0 / 30.0).expect("valid");
        pidf.reset(&[0.0; 12]);
        let mut sensed = Sensed::with_pressures(6, 12);
        let (mut u_fb, mut out) = ([0.0; 6], [0.0; 12]);
        for v in &ticks {
            sensed.q.copy_from_slice(&v[12..18]);
            sensed.pressure.copy_from_slice(&v[18..30]);
            pidf.command(&v[0..6], &v[6..12], &sensed, &v[6..12], &mut u_fb, &mut out);
            for u in out {
                prop_assert!(
                    u.is_finite() && (0.0..=COMMAND_MAX_KPA).contains(&u),
                    "{u} kPa from {v:?}"
                );
            }
        }
    }
}
