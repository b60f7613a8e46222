//! The part of intertrack the fuzzer needs: the simulation core and the
//! scenario layer from the GUI-free crate `intertrack-core`, and the
//! decoding of fuzz inputs shared with `core/tests/integration/fuzz_corpus.rs`.

pub use intertrack_core::{scenario, sim};

pub mod inputs;
