//! wheelwear: wheel-profile wear of a railway vehicle under stochastic operation on a
//! rail network, after Szabó & Zobory (Periodica Polytechnica 1994/95).
//!
//! The modules follow the paper's pipeline (see `../shared/DESIGN.md`):
//! profiles → contact geometry and mechanics → vehicle–track dynamics → wear loads →
//! profile update and smoothing → mileage; the network and its semi-Markov operation
//! process drive the wear steps; the sweep runner, statistics and report sit on top.

pub mod contact;
pub mod cpu;
pub mod journal;
pub mod mileage;
pub mod network;
pub mod profile;
pub mod protocol;
pub mod report;
pub mod scenario;
#[cfg(test)]
mod scratch;
pub mod stats;
pub mod sweep;
pub mod track;
pub mod vehicle;
pub mod wear;
