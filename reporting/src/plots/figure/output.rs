//! Writing a figure's files: each format drawn, the SVGs given the font, and the sidecar.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::draw::{draw, draw_png, SUPERSAMPLING};
use super::font::{embed_font, register_font, relative_url};
use super::geometry::Drawn;
use super::model::{mark_identical, Figure, Format};
use super::sidecar::sidecar_json;
use crate::plots::error::PlotError;

/// Draws the figure into `dir` in each format and writes its sidecar `<name>.json`;
/// returns the files written. The SVGs reference `font_file` where given, else embed the
/// font.
pub fn write(
    figure: &Figure,
    dir: &Path,
    formats: &[Format],
    font_file: Option<&Path>,
) -> Result<Vec<PathBuf>, PlotError> {
    register_font()?;
    let mut figure = figure.clone();
    mark_identical(&mut figure);
    let figure = &figure;
    let mut written = Vec::new();
    let mut drawn_panels: Vec<Drawn> = Vec::new();
    for format in formats {
        let path = dir.join(format!("{}.{}", figure.name, format.extension()));
        let drawn = match format {
            Format::Png => draw_png(figure, &path, SUPERSAMPLING),
            Format::Svg => draw(
                figure,
                SVGBackend::new(&path, figure.size).into_drawing_area(),
                false,
                1,
            ),
        };
        drawn_panels = drawn
            .map_err(|e| PlotError::output(format!("{}: cannot draw: {e}", path.display())))?;
        if *format == Format::Svg {
            let url = font_file.map(|f| relative_url(dir, f));
            embed_font(&path, url.as_deref())?;
        }
        written.push(path);
    }
    let sidecar = dir.join(format!("{}.json", figure.name));
    let files: Vec<String> = written
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    let text = serde_json::to_string_pretty(&sidecar_json(figure, &files, &drawn_panels))
        .map_err(|e| PlotError::output(e.to_string()))?;
    std::fs::write(&sidecar, text + "\n")
        .map_err(|e| PlotError::output(format!("{}: cannot write: {e}", sidecar.display())))?;
    written.push(sidecar);
    Ok(written)
}
