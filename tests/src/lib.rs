//! System tests of skillmem live in `tests/`; this crate has no code of its own.
