//! The integration tests of the library, one module per file: each runs whole simulations (or
//! the engine's loops) and checks them against analytic or independent references.
//! `cargo test --release --test integration sedov::` runs one file's tests.

#[path = "common/mod.rs"]
mod common;

#[path = "block_timesteps.rs"]
mod block_timesteps;
#[path = "colliding_flows.rs"]
mod colliding_flows;
#[path = "density_eos.rs"]
mod density_eos;
#[path = "evrard.rs"]
mod evrard;
#[path = "gravity_accuracy.rs"]
mod gravity_accuracy;
#[path = "grid.rs"]
mod grid;
#[path = "hermite.rs"]
mod hermite;
#[path = "ics_file.rs"]
mod ics_file;
#[path = "initial_conditions.rs"]
mod initial_conditions;
#[path = "integrators.rs"]
mod integrators;
#[path = "meshless.rs"]
mod meshless;
#[path = "meshless_block_timesteps.rs"]
mod meshless_block_timesteps;
#[path = "meshless_finite_volume.rs"]
mod meshless_finite_volume;
#[path = "neighbour_search.rs"]
mod neighbour_search;
#[path = "output_control.rs"]
mod output_control;
#[path = "output_times.rs"]
mod output_times;
#[path = "parameter_errors.rs"]
mod parameter_errors;
#[path = "particle_kinds.rs"]
mod particle_kinds;
#[path = "polytrope.rs"]
mod polytrope;
#[path = "pressure_entropy.rs"]
mod pressure_entropy;
#[path = "python_snapshot.rs"]
mod python_snapshot;
#[path = "restart.rs"]
mod restart;
#[path = "runaway.rs"]
mod runaway;
#[path = "sedov.rs"]
mod sedov;
#[path = "self_gravity.rs"]
mod self_gravity;
#[path = "shock_tubes.rs"]
mod shock_tubes;
#[path = "sinks.rs"]
mod sinks;
#[path = "stars.rs"]
mod stars;
#[path = "timings.rs"]
mod timings;
#[path = "viscosity_switches.rs"]
mod viscosity_switches;
