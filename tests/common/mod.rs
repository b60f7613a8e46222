//! Shared test helpers. Not every integration test uses every item.
#![allow(dead_code)]

pub mod cli;
pub mod kittest;
pub mod reference;
