//! A figure as data — panels of named series — and its drawing with `plotters` into PNG
//! and SVG, plus a JSON sidecar that records what was drawn (series names, sources,
//! point counts, first/last/min/max values), so tests can check the data behind a figure
//! without looking at pixels.
//!
//! Text is drawn with the bundled DejaVu Sans (`assets/`), registered once; no system
//! fonts are needed.
//!
//! By job, each file importing only those below it: [`model`] (the figure as data),
//! [`geometry`] (views, clipping, legend places), [`font`], [`draw`] (plotters),
//! [`sidecar`] (the JSON) and [`output`] (the files of a figure).

mod draw;
mod font;
mod geometry;
mod model;
mod output;
mod sidecar;

pub use draw::{DrawError, SUPERSAMPLING};
pub use font::{relative_url, write_font_file, FONT_FILE};
pub use geometry::{arrowhead, clip, split_at_turns, thin, LegendBox};
pub use model::{
    color, mark_identical, Dash, Figure, Format, LegendAt, Marker, Panel, Series, Style,
    DEFAULT_SIZE, PALETTE,
};
pub use output::write;
