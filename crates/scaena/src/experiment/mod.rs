//! Experiments: sweeps of a scene's fields with measures against the law,
//! and the best single point source as evidence for the M1 verdict.
//!
//! - [`path`]: which number of a scene file is varied
//!   (`source.key.diameter_m`, `source[0].position_m.z`).
//! - [`measure`]: what is read off each run, and the law it is compared
//!   with.
//! - [`sweep`]: the runs (grid or zipped), in parallel, the CSV, the fits,
//!   the Markdown.
//! - [`plot`]: each measure against the varied value, prediction overlaid.
//! - [`fit`]: the single isotropic point source that best explains a
//!   rendered surface in least squares, with its residual map.
//!
//! Like the rest of the library this does no I/O: scene files come in as
//! values, results go out as strings and numbers.

pub mod fit;
pub mod measure;
pub mod path;
pub mod plot;
pub mod sweep;

pub use fit::{PointFit, fit_point_source, fit_scene};
pub use measure::Measure;
pub use path::FieldPath;
pub use sweep::{SweepFile, SweepResult, SweepSpec, Vary};

/// A number printed compactly: the shortest text that reads back to the
/// same value (`ryu`), without `-0`.
#[must_use]
pub fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return if x.is_nan() {
            "NaN".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let mut b = ryu::Buffer::new();
    // Values the renderer computed in f32 print as the f32 they are.
    let f = x as f32;
    let s = if f64::from(f) == x {
        b.format_finite(f)
    } else {
        b.format_finite(x)
    };
    s.strip_suffix(".0").unwrap_or(s).to_string()
}
