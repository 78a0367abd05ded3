//! A figure as data: a title over a grid of panels, each of named series with their
//! style, and the formats it is written as.

use serde_json::Value as Json;

use crate::plots::error::PlotError;

/// A figure's default size [px]: readable on a laptop screen.
pub const DEFAULT_SIZE: (u32, u32) = (1200, 800);

/// Ten colours that stay apart on white (Tableau 10).
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

pub fn color(i: usize) -> [u8; 3] {
    PALETTE[i % PALETTE.len()]
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Marker {
    Circle,
    Cross,
    Triangle,
}

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    Solid,
    Dashed,
    Dotted,
    LongDashed,
}

impl Dash {
    /// Dash and gap lengths [px]; `None` for a solid line.
    pub(super) fn pattern(self) -> Option<(u32, u32)> {
        match self {
            Dash::Solid => None,
            Dash::Dashed => Some((8, 5)),
            Dash::Dotted => Some((2, 4)),
            Dash::LongDashed => Some((18, 6)),
        }
    }

    /// What the sidecar calls the style of a line so stroked.
    pub(super) fn name(self) -> &'static str {
        match self {
            Dash::Solid => "line",
            Dash::Dashed => "dashed line",
            Dash::Dotted => "dotted line",
            Dash::LongDashed => "long-dashed line",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    Line { width: u32, dash: Dash },
    Markers { shape: Marker, size: u32 },
}

impl Style {
    pub const LINE: Style = Style::Line {
        width: 2,
        dash: Dash::Solid,
    };
    pub const THIN: Style = Style::Line {
        width: 1,
        dash: Dash::Solid,
    };
    pub const DASHED: Style = Style::Line {
        width: 2,
        dash: Dash::Dashed,
    };

    /// The line of the `i`-th of several variants overlaid: the first widest and solid,
    /// the later ones narrower and dashed, dotted…, so that where they lie on each other
    /// every one stays visible (the first's colour around the later ones' dashes).
    pub fn variant(i: usize) -> Style {
        const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::LongDashed];
        Style::Line {
            width: if i == 0 { 4 } else { 2 },
            dash: DASHES[i % DASHES.len()],
        }
    }
}

/// One curve (or set of markers) of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// The legend's text.
    pub name: String,
    /// Where the points come from: file, column(s), conversion.
    pub source: String,
    pub points: Vec<(f64, f64)>,
    pub color: [u8; 3],
    pub style: Style,
    /// Whether the series has a legend entry (of many alike, one does).
    pub legend: bool,
    /// Extra facts for the sidecar (the start of a phase-plane trajectory, …).
    pub info: Option<Json>,
    /// The name of an earlier series of the panel with the very same points (set when the
    /// figure is written; the legend says so).
    pub identical_to: Option<String>,
    /// Arrowheads along the line, in the direction of its points (phase-plane
    /// trajectories).
    pub arrows: bool,
}

impl Series {
    pub fn line(
        name: impl Into<String>,
        source: impl Into<String>,
        points: Vec<(f64, f64)>,
        color: [u8; 3],
    ) -> Self {
        Series {
            name: name.into(),
            source: source.into(),
            points,
            color,
            style: Style::LINE,
            legend: true,
            info: None,
            identical_to: None,
            arrows: false,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LegendAt {
    /// The corner where the series leave the most room.
    Auto,
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

/// One axes.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    /// With the unit: `time [s]`, `β [deg]`.
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// One metre (or unit) is as long on both axes (trajectories).
    pub equal_axes: bool,
    /// The x range is the data's, without padding (time axes).
    pub tight_x: bool,
    /// Fixed view ranges (else the data's).
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub legend: LegendAt,
    /// A remark shown after the panel's title (a signal that some runs lack, …).
    pub note: Option<String>,
    /// The y values are whole numbers (a gear): ticks only at whole numbers.
    pub integer_y: bool,
}

impl Panel {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            equal_axes: false,
            tight_x: false,
            x_range: None,
            y_range: None,
            legend: LegendAt::Auto,
            note: None,
            integer_y: false,
        }
    }

    pub fn time(title: impl Into<String>, y_label: impl Into<String>) -> Self {
        let mut p = Panel::new(title, "time [s]", y_label);
        p.tight_x = true;
        p
    }
}

/// A figure: a title over a grid of panels.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem of the figure's files.
    pub name: String,
    pub title: String,
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    pub size: (u32, u32),
}

impl Figure {
    pub fn new(name: impl Into<String>, title: impl Into<String>) -> Self {
        Figure {
            name: name.into(),
            title: title.into(),
            panels: Vec::new(),
            columns: 1,
            size: DEFAULT_SIZE,
        }
    }
}

/// Which files a figure is written as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Png,
    Svg,
}

impl Format {
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }

    pub fn parse(s: &str) -> Result<Format, PlotError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "png" => Ok(Format::Png),
            "svg" => Ok(Format::Svg),
            other => Err(PlotError::input(format!(
                "unknown format '{other}'; expected png or svg"
            ))),
        }
    }
}

/// A series' legend text: its name, and the series it lies on if it is identical to one.
pub(super) fn legend_text(s: &Series) -> String {
    match &s.identical_to {
        Some(other) => format!("{} (identical to {other})", s.name),
        None => s.name.clone(),
    }
}

/// Marks each line series whose points are exactly those of an earlier series of the same
/// panel (`identical_to`), so that the legend says why only one seems drawn.
pub fn mark_identical(figure: &mut Figure) {
    for panel in &mut figure.panels {
        for j in 1..panel.series.len() {
            if !matches!(panel.series[j].style, Style::Line { .. }) || !panel.series[j].legend {
                continue;
            }
            let same = (0..j).find(|&i| {
                let (a, b) = (&panel.series[i], &panel.series[j]);
                matches!(a.style, Style::Line { .. })
                    && a.legend
                    && a.points.len() == b.points.len()
                    && !a.points.is_empty()
                    && a.points.iter().zip(&b.points).all(|(p, q)| {
                        (p.0 == q.0 || p.0.is_nan() && q.0.is_nan())
                            && (p.1 == q.1 || p.1.is_nan() && q.1.is_nan())
                    })
            });
            panel.series[j].identical_to = same.map(|i| {
                let first = &panel.series[i];
                first
                    .identical_to
                    .clone()
                    .unwrap_or_else(|| first.name.clone())
            });
        }
    }
}
