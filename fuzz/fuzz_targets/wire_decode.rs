//! Any bytes, decoded as every message type of the wire: a value or a typed
//! error, never a panic, an abort or an allocation beyond the limit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skillmem_shared::dmp::Theta;
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{ExecRequest, LoopTiming, PredictRequest, RolloutCommand, RolloutReport};
use skillmem_shared::wire::decode;

fuzz_target!(|bytes: &[u8]| {
    let _ = decode::<RolloutCommand>(bytes);
    let _ = decode::<RolloutReport>(bytes);
    let _ = decode::<ElmModel>(bytes);
    let _ = decode::<ExecRequest>(bytes);
    let _ = decode::<PredictRequest>(bytes);
    let _ = decode::<LoopTiming>(bytes);
    let _ = decode::<Theta>(bytes);
});
