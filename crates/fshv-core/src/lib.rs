//! # fshv-core
//!
//! Course keeping of a fully submerged hydrofoil vessel (FSHV) in irregular waves, after
//! Liu, Xu & Zhang (2017), "Robust course keeping control of a fully submerged hydrofoil
//! vessel with actuator dynamics: a singular perturbation approach", as corrected by the
//! project's `MODEL.md` (every `[fix]` there is implemented here).
//!
//! Layers, bottom up:
//! - [`model`]: the roll/yaw vessel, eqs. (1)–(8), and the flap servo, eqs. (11)–(12), as
//!   pure functions of state and input;
//! - [`fields`]: the parameter types' fields walked by name (what the binding converts);
//! - [`control`]: the discrete-time controllers (RISE slow loop (37)–(44), DOB fast loop
//!   (22)–(25), the state-feedback baseline, the reference model) and the slow estimator
//!   with sensor-fault gating (MODEL.md §17–18). `no_std`, no heap, generic over `f32`
//!   and `f64`;
//! - [`flap_limits`]: the plant servo's deflection stops and rate limits and their
//!   per-run counts (MODEL.md §12), `no_std`;
//! - [`sea`] (std): spectra, equal-energy components and the wave moments (MODEL.md §8);
//! - [`spreading`] (std): directional spreading of short-crested seas (MODEL.md §14);
//! - [`sensors`] (std): bias, noise, quantisation and delay of the measurements (MODEL.md §13);
//! - [`sim`] (std): the multi-rate scheme of MODEL.md §9 and its logging;
//! - [`hil`]: the plant in the loop with real firmware over UDP (docs/hil.md): its
//!   frame codec [`hil::frame`] is `no_std` and heap-free, the server and client std;
//! - [`batch`] (std): Monte Carlo batches over drawn sea states and plant uncertainty,
//!   each run's draws keyed by (seed, run index), in parallel on a local rayon pool;
//!
//! Without the default `std` feature the crate is `#![no_std]`: only [`model`],
//! [`control`], [`flap_limits`] and [`hil::frame`] remain, which is what firmware embeds.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
// One audited exception: the AVX2 dispatch of the wave sums (`sea::WaveField::incidence`).
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod control;
pub mod error;
pub mod fields;
pub mod flap_limits;
pub mod hil;
pub mod model;
pub mod real;

#[cfg(feature = "std")]
pub mod batch;
#[cfg(feature = "std")]
pub mod metrics;
#[cfg(feature = "std")]
pub mod sea;
#[cfg(feature = "std")]
pub mod sensors;
#[cfg(feature = "std")]
pub mod sim;
#[cfg(feature = "std")]
pub mod spreading;

pub use error::Error;
pub use flap_limits::FlapLimits;
pub use real::Real;
