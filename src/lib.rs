//! perceive: robots that learn to perceive and act, after Talbott (2015), *Learning to
//! Perceive*. See the README for the map of modules to chapters of the dissertation.

pub mod affordance;
pub mod checkpoint;
pub mod control;
pub mod dataset;
pub mod dynamics;
pub mod experiment;
pub mod ilqg;
pub mod io;
pub mod metrics;
pub mod objects;
pub mod oculomotor;
pub mod pneumatics;
pub mod report;
pub mod robot;
pub mod saliency;
pub mod shard;
pub mod sim;
#[cfg(feature = "vision")]
pub mod vision;

/// The README's examples, compiled and run as doctests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
