//! Drawing a figure with `plotters`: PNG (supersampled, then scaled down) or any backend
//! (SVG), panel by panel — mesh, lines, markers, arrowheads and legend.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::font::FONT;
use super::geometry::{arrowhead, clip, place_legend, split_at_turns, thin, view, Drawn};
use super::model::{legend_text, Figure, LegendAt, Marker, Panel, Style};

const FIGURE_TITLE_PX: u32 = 26;
/// Room above the figure's title [px].
const FIGURE_TITLE_TOP_PX: u32 = 8;
const PANEL_TITLE_PX: u32 = 20;
const AXIS_LABEL_PX: u32 = 18;
const TICK_LABEL_PX: u32 = 15;
const LEGEND_PX: u32 = 15;
const MARGIN_PX: u32 = 12;
const MARGIN_RIGHT_PX: u32 = 28;
const X_LABEL_AREA_PX: u32 = 50;
const Y_LABEL_AREA_PX: u32 = 80;

/// Tick labels with as many decimals as the tick spacing needs, and no `-0.0`.
fn tick_formatter(span: f64) -> impl Fn(&f64) -> String {
    let step = span / 8.0;
    let decimals = if step.is_finite() && step > 0.0 {
        (-step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        0
    };
    move |v: &f64| {
        let v = if v.abs() < span.abs() * 1e-9 { 0.0 } else { *v };
        format!("{v:.decimals$}")
    }
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Why a figure could not be drawn.
#[derive(Debug)]
pub enum DrawError {
    /// plotters failed on its backend (whose error type depends on the backend): its
    /// message.
    Plotters(String),
    /// The PNG file cannot be created.
    File(std::io::Error),
    /// The PNG cannot be encoded.
    Encode(image::ImageError),
}

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DrawError::Plotters(message) => f.write_str(message),
            DrawError::File(e) => e.fmt(f),
            DrawError::Encode(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for DrawError {}

/// How many times larger a PNG is drawn before it is scaled down: plotters' bitmap
/// backend blends only some edges (thin lines, polygon spans, glyphs), not the grid, axes,
/// ticks, dashes' ends or markers' outlines; the averaging of each 2 x 2 block of pixels
/// smooths every edge.
pub const SUPERSAMPLING: u32 = 2;

/// Draws the figure at [`SUPERSAMPLING`] times its size and writes it scaled down to its
/// size, each pixel the mean of the block it covers: smooth lines and text.
pub(super) fn draw_png(figure: &Figure, path: &Path, k: u32) -> Result<Vec<Drawn>, DrawError> {
    let (w, h) = figure.size;
    let (big_w, big_h) = (w * k, h * k);
    let mut big = vec![255u8; (big_w * big_h * 3) as usize];
    let boxes;
    {
        let root = BitMapBackend::with_buffer(&mut big, (big_w, big_h)).into_drawing_area();
        boxes = draw(figure, root, true, k)?;
    }
    let mut small = vec![0u8; (w * h * 3) as usize];
    let n = k * k;
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..k {
                    for dx in 0..k {
                        let i = (((y * k + dy) * big_w + x * k + dx) * 3 + c) as usize;
                        sum += u32::from(big[i]);
                    }
                }
                small[((y * w + x) * 3 + c) as usize] = ((sum + n / 2) / n) as u8;
            }
        }
    }
    // Best compression with adaptive filters: the blended edges make more colours.
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder as _;
    let file = std::fs::File::create(path).map_err(DrawError::File)?;
    PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        CompressionType::Best,
        FilterType::Adaptive,
    )
    .write_image(&small, w, h, image::ColorType::Rgb8)
    .map_err(DrawError::Encode)?;
    Ok(boxes)
}

/// Draws the figure; `k` scales every length in pixels (fonts, margins, line widths,
/// markers) for a figure drawn `k` times its size.
pub(super) fn draw<DB: DrawingBackend>(
    figure: &Figure,
    root: DrawingArea<DB, Shift>,
    raster: bool,
    k: u32,
) -> Result<Vec<Drawn>, DrawError> {
    let text = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError::Plotters(e.to_string());
    root.fill(&WHITE).map_err(text)?;
    // plotters places the title's top at the area's edge, which clips the ascenders of
    // the bundled font: a few pixels of room above it.
    let body = root
        .margin(k * FIGURE_TITLE_TOP_PX, 0, 0, 0)
        .titled(&figure.title, (FONT, k * FIGURE_TITLE_PX).into_font())
        .map_err(text)?;
    let columns = figure.columns.max(1);
    let rows = figure.panels.len().div_ceil(columns).max(1);
    let areas = body.split_evenly((rows, columns));
    let mut boxes = Vec::new();
    for (panel, area) in figure.panels.iter().zip(areas.iter()) {
        boxes.push(draw_panel(panel, area, raster, k)?);
    }
    root.present().map_err(text)?;
    Ok(boxes)
}

fn shape(color: RGBColor, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: color.to_rgba(),
        filled: false,
        stroke_width: width,
    }
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
    raster: bool,
    k: u32,
) -> Result<Drawn, DrawError> {
    let text = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError::Plotters(e.to_string());
    let title = match &panel.note {
        Some(note) => format!("{} ({note})", panel.title),
        None => panel.title.clone(),
    };
    let area = area
        .titled(&title, (FONT, k * PANEL_TITLE_PX).into_font())
        .map_err(text)?;
    let (w, h) = area.dim_in_pixel();
    let plot_px = (
        w.saturating_sub(k * (MARGIN_PX + MARGIN_RIGHT_PX + Y_LABEL_AREA_PX)),
        h.saturating_sub(k * (2 * MARGIN_PX + X_LABEL_AREA_PX)),
    );
    let (xr, yr) = view(panel, plot_px);
    // The legend's box, as plotters lays it out: the texts, the sample area and margins.
    let legend_texts: Vec<String> = panel
        .series
        .iter()
        .filter(|s| s.legend)
        .map(legend_text)
        .collect();
    // Lines and markers are clipped to the view before the legend raises it.
    let clip_y = yr;
    let (yr, legend) = if legend_texts.is_empty() {
        (yr, None)
    } else {
        let font: TextStyle = (FONT, k * LEGEND_PX).into_font().into();
        let mut lines = MultiLineText::<(i32, i32), &str>::new((0, 0), &font);
        for t in &legend_texts {
            lines.push_line(t.as_str());
        }
        let (tw, th) = lines.estimate_dimension().unwrap_or((
            legend_texts.len() as i32 * 10,
            legend_texts.len() as i32 * 20,
        ));
        let size = (
            f64::from(tw) + f64::from(k * (30 + 2 * 10)),
            f64::from(th) + f64::from(k * 2 * 10),
        );
        let (yr, b) = place_legend(panel, xr, yr, plot_px, size);
        (yr, Some(b))
    };
    let mut chart = ChartBuilder::on(&area)
        .margin(k * MARGIN_PX)
        .margin_right(k * MARGIN_RIGHT_PX)
        .x_label_area_size(k * X_LABEL_AREA_PX)
        .y_label_area_size(k * Y_LABEL_AREA_PX)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(text)?;
    let x_ticks = tick_formatter(xr.1 - xr.0);
    let y_format = tick_formatter(yr.1 - yr.0);
    let integer_y = panel.integer_y;
    let y_ticks = move |v: &f64| {
        if integer_y {
            // Whole numbers only; a tick between two is left unlabelled.
            if (v - v.round()).abs() < 1e-9 {
                format!("{:.0}", v.round() + 0.0)
            } else {
                String::new()
            }
        } else {
            y_format(v)
        }
    };
    let y_labels = if integer_y {
        ((yr.1 - yr.0).floor() as usize + 1).clamp(2, 12)
    } else {
        8
    };
    chart
        .configure_mesh()
        .x_label_formatter(&x_ticks)
        .y_label_formatter(&y_ticks)
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style((FONT, k * TICK_LABEL_PX))
        .axis_desc_style((FONT, k * AXIS_LABEL_PX))
        .bold_line_style(RGBColor(205, 205, 205).stroke_width(k))
        .light_line_style(RGBColor(238, 238, 238).stroke_width(k))
        .axis_style(BLACK.stroke_width(k))
        .set_all_tick_mark_size(k * 5)
        .x_labels(10)
        .y_labels(y_labels)
        .draw()
        .map_err(text)?;
    let mut any_legend = false;
    for s in &panel.series {
        let c = rgb(s.color);
        let mut labelled = false;
        match s.style {
            Style::Line { width, dash } => {
                let width = width * k;
                // A bitmap draws a wide path as one mitred polygon, which spikes and
                // leaves holes where the line turns back on itself: there the path is
                // drawn in pieces that do not turn sharply.
                let sharp = raster && width > k;
                let pattern = dash.pattern().map(|(on, off)| (on * k, off * k));
                for piece in clip(&s.points, xr, clip_y) {
                    let piece = thin(&piece, xr, yr, plot_px);
                    let parts = if sharp {
                        split_at_turns(&piece, xr, yr, plot_px)
                    } else {
                        vec![piece]
                    };
                    for part in parts {
                        let style = shape(c, width);
                        let anno = match pattern {
                            Some((on, off)) => chart
                                .draw_series(DashedLineSeries::new(part, on, off, style))
                                .map_err(text)?,
                            None => chart
                                .draw_series(LineSeries::new(part, style))
                                .map_err(text)?,
                        };
                        if s.legend && !labelled {
                            anno.label(legend_text(s)).legend(
                                move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                                    let style = shape(c, width.max(2 * k));
                                    let ends = vec![(x, y), (x + 22 * k as i32, y)];
                                    match pattern {
                                        Some((on, off)) => {
                                            plotters::element::DashedPathElement::new(
                                                ends,
                                                on.min(8 * k),
                                                off.min(4 * k),
                                                style,
                                            )
                                            .into_dyn()
                                        }
                                        None => PathElement::new(ends, style).into_dyn(),
                                    }
                                },
                            );
                            labelled = true;
                        }
                    }
                }
                if s.arrows {
                    let in_view: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|p| p.1 >= clip_y.0 && p.1 <= clip_y.1)
                        .collect();
                    if let Some(head) = arrowhead(&in_view, xr, yr, plot_px, f64::from(k)) {
                        chart
                            .draw_series(std::iter::once(Polygon::new(head, c.filled())))
                            .map_err(text)?;
                    }
                }
            }
            Style::Markers { shape: m, size } => {
                let size = size * k;
                let visible: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|p| p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= clip_y.0 && p.1 <= clip_y.1)
                    .collect();
                let filled = c.filled();
                let outline = shape(c, 2 * k);
                let anno = match m {
                    Marker::Circle => chart
                        .draw_series(visible.iter().map(|p| Circle::new(*p, size, filled)))
                        .map_err(text)?,
                    Marker::Cross => chart
                        .draw_series(visible.iter().map(|p| Cross::new(*p, size, outline)))
                        .map_err(text)?,
                    Marker::Triangle => chart
                        .draw_series(
                            visible
                                .iter()
                                .map(|p| TriangleMarker::new(*p, size, filled)),
                        )
                        .map_err(text)?,
                };
                if s.legend {
                    anno.label(legend_text(s)).legend(
                        move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                            match m {
                                Marker::Circle => {
                                    Circle::new((x + 11 * k as i32, y), size, filled).into_dyn()
                                }
                                Marker::Cross => {
                                    Cross::new((x + 11 * k as i32, y), size, outline).into_dyn()
                                }
                                Marker::Triangle => {
                                    TriangleMarker::new((x + 11 * k as i32, y), size, filled)
                                        .into_dyn()
                                }
                            }
                        },
                    );
                    labelled = true;
                }
            }
        }
        if s.legend && !labelled {
            // Nothing of the series is in view; it still gets its legend entry.
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(text)?
                .label(legend_text(s))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22 * k as i32, y)], shape(c, 2 * k))
                });
        }
        any_legend |= s.legend;
    }
    if any_legend {
        chart
            .configure_series_labels()
            .position(match legend.map_or(LegendAt::UpperRight, |b| b.corner) {
                LegendAt::Auto | LegendAt::UpperRight => SeriesLabelPosition::UpperRight,
                LegendAt::UpperLeft => SeriesLabelPosition::UpperLeft,
                LegendAt::LowerRight => SeriesLabelPosition::LowerRight,
                LegendAt::LowerLeft => SeriesLabelPosition::LowerLeft,
            })
            .background_style(WHITE.mix(0.88))
            .border_style(RGBColor(150, 150, 150))
            .label_font((FONT, k * LEGEND_PX))
            .legend_area_size(k * 30)
            .margin(k * 10)
            .draw()
            .map_err(text)?;
    }
    Ok(Drawn {
        x_view: xr,
        y_view: yr,
        legend,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::figure::font::register_font;
    use crate::plots::figure::model::Series;
    use crate::plots::figure::model::{color, PALETTE};

    #[test]
    fn pngs_are_anti_aliased() {
        // plotters blends the edges of lines (and of text) itself, but not the grid, the
        // axes and the ticks; drawn at twice the size and averaged, every edge blends.
        let dir = std::env::temp_dir().join(format!("aa-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut f = Figure::new("aa", "anti-aliasing");
        f.size = (400, 300);
        let mut p = Panel::new("nearly flat", "x [-]", "y [-]");
        let mut line = Series::line("a", "", vec![(0.0, 0.0), (1.0, 0.1)], color(0));
        line.style = Style::variant(0);
        line.legend = false; // a legend box would blend over the line
        p.series.push(line);
        p.y_range = Some((-0.5, 0.6));
        f.panels.push(p);
        register_font().unwrap();
        let blended = |k: u32| {
            let path = dir.join(format!("aa{k}.png"));
            draw_png(&f, &path, k).unwrap();
            let png = image::open(&path).unwrap().to_rgb8();
            assert_eq!(png.dimensions(), (400, 300));
            // Pixels of no colour that was drawn: blends of the line, grid and text
            // with what is under them.
            let drawn: [[u8; 3]; 5] = [
                [255, 255, 255],
                PALETTE[0],
                [205, 205, 205],
                [238, 238, 238],
                [0, 0, 0],
            ];
            png.pixels().filter(|px| !drawn.contains(&px.0)).count()
        };
        let (plain, smooth) = (blended(1), blended(SUPERSAMPLING));
        assert!(
            smooth > 2 * plain,
            "blended pixels: {plain} drawn as is, {smooth} supersampled"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
