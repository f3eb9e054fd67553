//! The library's integration tests, one test binary (each file was a
//! binary of its own: nineteen links of the library and its dependencies
//! in every release build of the tests). One module per file:
//!
//! - `physics`: inverse square, cosine law, similar triangles,
//!   superposition, convergence, against closed forms;
//! - `fast_equals_naive`: the fast renderer gives the naive renderer's
//!   numbers bit for bit, for any thread count;
//! - `converged_disc`, `converged_panel`: the converged soft sources;
//! - `photometric_frame`, `eulumdat`, `stages`: profiles and real-stage
//!   features;
//! - `audience`, `audience_keyframes`, `audience_smooth`: the audience's
//!   view, light in fog, keyframes;
//! - `analysis_rules`, `experiments`, `figure_view`: the analysis, sweeps
//!   and fits, the figures' views;
//! - `golden`, `results_schema`, `output_bounds`, `scene_errors`: the
//!   results against their golden files and schema, bounded outputs,
//!   refused input.
//!
//! One module alone: `cargo test --release -p scaena --test suite physics`.

mod common;

mod analysis_rules;
mod audience;
mod audience_keyframes;
mod audience_smooth;
mod converged_disc;
mod converged_panel;
mod eulumdat;
mod experiments;
mod fast_equals_naive;
mod figure_view;
mod golden;
mod output_bounds;
mod photometric_frame;
mod physics;
mod results_schema;
mod scene_errors;
mod stages;
