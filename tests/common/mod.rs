//! Shared test helpers of the app's test binaries (tests/app, tests/gui).
//! Not every test uses every item.
#![allow(dead_code)]

pub mod cli;
pub mod kittest;
