//! SVG figures a teacher can put on a slide: the wall image with shadow
//! outlines and a metre scale; a plan (top view) and a side elevation of the
//! stage with the sources, the people and the surfaces, with rays to the
//! shadow edges; a brightness profile across a shadow edge; the verdicts.
//!
//! Every figure is one self-contained SVG string (the wall image is an
//! embedded PNG). Text uses the generic `sans-serif` family.
//!
//! One file per panel kind: `page` lays the panels out; `surface` draws
//! a receiving surface's image, `stage` the plan and the elevation (on the
//! views of `view`), `profile` the brightness profile, `verdict` the
//! verdicts; `palette` and `text` hold the colours and the text helpers
//! they share.

mod page;
mod palette;
mod profile;
mod stage;
mod surface;
mod text;
mod verdict;
mod view;

pub use page::{scene_figure, scene_figure_with_pngs};
pub use palette::{OKABE_ITO, source_swatch};
pub use text::{esc, fmt_num};
