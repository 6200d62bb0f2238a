//! # fshv-core
//!
//! Course keeping of a fully submerged hydrofoil vessel (FSHV) in irregular waves, after
//! Liu, Xu & Zhang (2017), "Robust course keeping control of a fully submerged hydrofoil
//! vessel with actuator dynamics: a singular perturbation approach", as corrected by the
//! project's `MODEL.md` (every `[fix]` there is implemented here).
//!
//! Layers, bottom up; each module imports only from its own layer and those before it
//! (`tests/layers.rs` reads the sources to hold that, and that no modules import each
//! other in a cycle):
//! - [`real`], [`error`], [`fields`]: the scalar type (`f32` or `f64`), the heap-free
//!   errors naming the field at fault, and the parameter types' fields walked by name
//!   (what the binding converts);
//! - [`model`]: the roll/yaw vessel, eqs. (1)–(8), and the flap servo, eqs. (11)–(12), as
//!   pure functions of state and input;
//! - [`control`]: the discrete-time controllers (RISE slow loop (37)–(44), DOB fast loop
//!   (22)–(25), the state-feedback baseline, the reference model) and the slow estimator
//!   with sensor-fault gating (MODEL.md §17–18). `no_std`, no heap, generic over `f32`
//!   and `f64`. Firmware embeds this layer, so it reaches none above;
//! - [`sea`] (std): spectra, equal-energy components and the wave moments (MODEL.md §8),
//!   with [`sea::spreading`], the directions of short-crested seas (MODEL.md §14);
//! - [`plant`]: the plant's parts beyond the model: [`plant::flap_limits`], the servo's
//!   deflection stops and rate limits and their per-run counts (MODEL.md §12), `no_std`;
//!   [`plant::sensors`] (std), bias, noise, quantisation and delay of the measurements
//!   (MODEL.md §13);
//! - [`metrics`] (std): a run's metrics, accumulated tick by tick (MODEL.md §9's
//!   logging rule, §12, §15);
//! - [`sim`] (std): the multi-rate scheme of MODEL.md §9, the plant stepped by it, and its
//!   logging;
//! - [`batch`] (std): Monte Carlo batches over drawn sea states and plant uncertainty,
//!   each run's draws keyed by (seed, run index), in parallel on a local rayon pool
//!   (docs/montecarlo.md);
//! - [`hil`]: the plant in the loop with real firmware over UDP (docs/hil.md): its
//!   frame codec [`hil::frame`] is `no_std` and heap-free, the server and client std.
//!
//! Without the default `std` feature the crate is `#![no_std]`: only [`model`],
//! [`control`], [`plant::flap_limits`] and [`hil::frame`] remain, which is what firmware embeds.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
// Two audited exceptions: the AVX2 dispatch of the wave sums (`sea::WaveField::incidence`)
// and the AVX dispatch of the slow estimator's tick (`control::estimator::SlowEstimator::
// {correct_and_predict, advance}`), each taken only when the running CPU reports the feature.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod control;
pub mod error;
pub mod fields;
pub mod hil;
pub mod model;
pub mod plant;
pub mod real;

#[cfg(feature = "std")]
pub mod batch;
#[cfg(feature = "std")]
pub mod metrics;
#[cfg(feature = "std")]
pub mod sea;
#[cfg(feature = "std")]
pub mod sim;

pub use error::Error;
pub use real::Real;

// The pre-0.2 paths, kept so that downstream code written against them still compiles;
// hidden so that the docs show each item once, where its layer puts it.
#[doc(hidden)]
pub use plant::flap_limits;
#[doc(hidden)]
pub use plant::flap_limits::FlapLimits;
#[doc(hidden)]
#[cfg(feature = "std")]
pub use plant::sensors;
#[doc(hidden)]
#[cfg(feature = "std")]
pub use sea::spreading;
