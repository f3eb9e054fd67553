//! The Lab in real headless Chromium, through chromedriver: every browser
//! test in one test binary, so that they share one build (each file was a
//! binary of its own, and each took 20–30 s of the release build to
//! compile and link the same browser client). They run when
//! `/usr/bin/chromium` and `/usr/bin/chromedriver` are installed (or with
//! `SCAENA_BROWSER_TESTS=1`, which makes a missing browser a failure).
//!
//! The browser tests take the browser one at a time: [`support::Driver`]
//! holds a lock from its start to its end, so that no drag-rate
//! measurement competes with a second browser for the CPU, as when each
//! file ran alone. One module per former file:
//!
//! - `lab_page`: the Lab page, scenario by scenario;
//! - `browser_audience`: the audience's view and the time slider;
//! - `browser_bench`: the drag benchmark (`--nocapture` prints it);
//! - `browser_class`: the Lab used by a class;
//! - `browser_view`: the isolux contours against closed forms;
//! - `browser_wasm`: the engine in the page, served and offline.
//!
//! One module alone: `cargo test --release -p scaena-server --test browser
//! browser_bench -- --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[macro_use]
mod support;

mod browser_audience;
mod browser_bench;
mod browser_class;
mod browser_view;
mod browser_wasm;
mod lab_page;
