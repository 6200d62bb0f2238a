//! The parts of the simulated plant beyond the vessel and servo dynamics of
//! [`model`](crate::model): what the hardware does to the servo's state and to what the
//! controllers measure. The controllers never see these; the simulator and the HIL
//! server put them between the model and the controllers.
//!
//! - [`flap_limits`] (`no_std`, heap-free): the servo's deflection stops and rate
//!   limits, projected after every substep, and their per-run counts (MODEL.md §12);
//! - [`sensors`] (std): bias, noise, quantisation and delay of the measurements
//!   (MODEL.md §13), the quantiser's arithmetic in `quantise`;
//! - [`faults`] (std): dropouts, stuck sensors and spikes of the slow channels (MODEL.md §18),
//!   applied by the sensor model after its chain.
//!
//! The plant stepped through MODEL.md §9's scheme, [`sim::Plant`](crate::sim::Plant),
//! stays in [`sim`](crate::sim): it is made from a `Simulator` and its `RunOptions`, and
//! its state (the tick, the substep, the stages computed ahead) is the multi-rate
//! scheme's, so here it would import the layer above.
#[cfg(feature = "std")]
pub mod faults;
pub mod flap_limits;
#[cfg(feature = "std")]
mod noise;
#[cfg(feature = "std")]
mod quantise;
#[cfg(feature = "std")]
pub mod sensors;
