//! Any bytes, decoded as every message type of the wire: a value or a typed
//! error, never a panic, an abort or an allocation beyond the limit.
//!
//! The input is tried twice: as it is (envelope checks), and behind a valid
//! envelope whose kind is the input's first byte, so that the fuzzer spends
//! its time in the payload decoders instead of guessing the magic.
//!
//! What decodes is then used as its receivers use it — every DOF of a θ,
//! every channel of a record's signals (after `RolloutRecord::check`, as
//! the learner does) — so that a value that decodes but breaks its type's
//! invariant is a crash too. (A θ whose value count was not DOF × (K + 2)
//! decoded, and panicked on its first slice, before `Theta` checked it.)
#![no_main]

use libfuzzer_sys::fuzz_target;
use skillmem_shared::dmp::Theta;
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{ExecRequest, LoopTiming, PredictRequest, RolloutCommand, RolloutReport};
use skillmem_shared::msg::RolloutOutcome;
use skillmem_shared::signal::Signal;
use skillmem_shared::wire::{decode, WIRE_VERSION};

/// Receivers compare the DOF with their robot's first; a few suffice here.
const DOF: usize = 64;

fn use_theta(t: &Theta) {
    for j in 0..t.dof().min(DOF) {
        std::hint::black_box(t.of_dof(j));
    }
}

fn use_signal(s: &Signal) {
    for j in 0..s.channels().min(DOF) {
        std::hint::black_box(s.channel(j));
    }
}

fn all(bytes: &[u8]) {
    if let Ok(cmd) = decode::<RolloutCommand>(bytes) {
        use_theta(&cmd.theta);
    }
    if let Ok(report) = decode::<RolloutReport>(bytes) {
        if let RolloutOutcome::Done(r) = &report.outcome {
            let dof = r.q_ref.channels();
            if r.check(dof).is_ok() {
                std::hint::black_box(r.mse());
            }
            for s in [&r.q_ref, &r.q, &r.u_ffwd, &r.u_fb] {
                use_signal(s);
            }
        }
    }
    let _ = decode::<ElmModel>(bytes);
    let _ = decode::<ExecRequest>(bytes);
    let _ = decode::<PredictRequest>(bytes);
    let _ = decode::<LoopTiming>(bytes);
    if let Ok(t) = decode::<Theta>(bytes) {
        use_theta(&t);
    }
}

fuzz_target!(|bytes: &[u8]| {
    all(bytes);
    if let Some((&kind, payload)) = bytes.split_first() {
        let mut framed = vec![b'S', b'K', WIRE_VERSION, kind % 16];
        framed.extend_from_slice(payload);
        all(&framed);
    }
});
