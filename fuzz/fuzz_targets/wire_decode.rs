//! Any bytes, decoded as every message type of the wire: a value or a typed
//! error, never a panic, an abort or an allocation beyond the limit.
//!
//! The input is tried twice: as it is (envelope checks), and behind a valid
//! envelope whose kind is the input's first byte, so that the fuzzer spends
//! its time in the payload decoders instead of guessing the magic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skillmem_shared::dmp::Theta;
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{ExecRequest, LoopTiming, PredictRequest, RolloutCommand, RolloutReport};
use skillmem_shared::wire::{decode, WIRE_VERSION};

fn all(bytes: &[u8]) {
    let _ = decode::<RolloutCommand>(bytes);
    let _ = decode::<RolloutReport>(bytes);
    let _ = decode::<ElmModel>(bytes);
    let _ = decode::<ExecRequest>(bytes);
    let _ = decode::<PredictRequest>(bytes);
    let _ = decode::<LoopTiming>(bytes);
    let _ = decode::<Theta>(bytes);
}

fuzz_target!(|bytes: &[u8]| {
    all(bytes);
    if let Some((&kind, payload)) = bytes.split_first() {
        let mut framed = vec![b'S', b'K', WIRE_VERSION, kind % 16];
        framed.extend_from_slice(payload);
        all(&framed);
    }
});
