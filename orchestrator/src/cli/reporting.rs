//! `plot` and `report`: figures of finished runs, and homework pages.

use std::path::PathBuf;

use reporting::plots::{self, Format, PlotRequest, Selection, SignalOptions};
use reporting::report::{self, Provenance, ReportError, ReportOptions};

use super::common::{mark_study, results_folder, EXIT_CONFIG, EXIT_FAILED, EXIT_IO};

#[derive(Debug, Clone, clap::Args)]
pub struct PlotArgs {
    /// Run folders (with log.csv) or log files; phase-plane folders for --homework hw3/hw4.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Signals to plot, comma-separated: component.variable, or a variable that one
    /// component logs (beta).
    #[arg(long, value_delimiter = ',', required_unless_present = "homework")]
    signals: Vec<String>,
    /// The x axis: time, or a signal (plant.X with plant.Y, --equal-axes, for a trajectory).
    #[arg(long, default_value = "time")]
    x: String,
    /// All signals in one axes instead of one panel per signal.
    #[arg(long)]
    overlay: bool,
    /// The same scale on both axes.
    #[arg(long)]
    equal_axes: bool,
    /// Keep the logged SI units (default: angles in deg, rates in deg/s; phase planes too).
    #[arg(long)]
    si: bool,
    /// A homework sheet's figure set instead of --signals: hw1, hw2, hw3, hw4, hw5.
    #[arg(long, conflicts_with = "signals")]
    homework: Option<String>,
    /// Folder for the figures (default: RUN/plots for one run, else runs/plots/<date-time>-<pid>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// File name (without extension) of the --signals figure.
    #[arg(long, default_value = "signals")]
    name: String,
    /// Formats, comma-separated: png, svg.
    #[arg(long, value_delimiter = ',', default_value = "png,svg")]
    format: Vec<String>,
    /// Figure size in pixels, WIDTHxHEIGHT (default 1200x800).
    #[arg(long)]
    size: Option<String>,
}

#[derive(Debug, Clone, clap::Args)]
pub struct ReportArgs {
    /// A report config (see configs/reports/).
    config: PathBuf,
    /// Folder for the page, its figures and its runs (default: runs/<report>/<date-time>-<pid>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// With --out: clear the folder first if it holds files.
    #[arg(long)]
    force: bool,
    /// Override a config value, in TOML syntax, as `run` takes it (repeatable); laid over every scenario the report's sections run (before a [sweep] variant's own overrides).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

/// `WIDTHxHEIGHT` in pixels, each 200 to 8000.
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--size '{s}': expected WIDTHxHEIGHT in pixels, e.g. 1200x800");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if (200..=8000).contains(&w) && (200..=8000).contains(&h) {
        Ok((w, h))
    } else {
        Err(bad())
    }
}

impl PlotArgs {
    fn request(&self) -> Result<PlotRequest, String> {
        let formats = self
            .format
            .iter()
            .map(|f| Format::parse(f).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, _>>()?;
        let selection = match &self.homework {
            Some(name) => Selection::Homework(name.clone()),
            None => Selection::Signals {
                name: self.name.clone(),
                signals: self.signals.clone(),
                options: SignalOptions {
                    x: self.x.clone(),
                    overlay: self.overlay,
                    equal_axes: self.equal_axes,
                    si: self.si,
                },
            },
        };
        Ok(PlotRequest {
            inputs: self.inputs.clone(),
            selection,
            out: self.out.clone(),
            formats,
            size: self.size.as_deref().map(parse_size).transpose()?,
            font_file: None,
            si: self.si,
        })
    }
}

pub fn plot(args: &PlotArgs) -> i32 {
    let request = match args.request() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    match plots::plot(&request) {
        Ok((dir, files)) => {
            for f in &files {
                println!("{}", f.display());
            }
            println!("plots: {}", dir.display());
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            if e.output {
                EXIT_IO
            } else {
                EXIT_CONFIG
            }
        }
    }
}

pub fn report(args: &ReportArgs) -> i32 {
    let stem = args
        .config
        .file_stem()
        .map_or("report".into(), |s| s.to_string_lossy().into_owned());
    let out = match results_folder(args.out.as_deref(), &stem, args.force) {
        Ok(dir) => dir,
        Err(code) => return code,
    };
    if let Err(code) = mark_study(&out, "report", &stem) {
        return code;
    }
    hosting::signals::install();
    transport::quiet_iceoryx_logging();
    let options = ReportOptions {
        config: args.config.clone(),
        out: out.clone(),
        overrides: args.overrides.clone(),
        provenance: Provenance {
            version: env!("CARGO_PKG_VERSION").into(),
            commit: env!("BENCH_GIT_COMMIT").into(),
            command: std::env::args().skip(1).collect(),
        },
    };
    match report::run(&options) {
        Ok(page) => {
            println!("report: {}", page.display());
            println!("results: {}", out.display());
            0
        }
        Err(e) => {
            if let ReportError::Sections { page, .. } = &e {
                println!("report: {}", page.display());
                println!("results: {}", out.display());
            }
            eprintln!("error: {e}");
            match e {
                ReportError::Config(_) => EXIT_CONFIG,
                ReportError::Sections { .. } => EXIT_FAILED,
                ReportError::Io { .. } => EXIT_IO,
            }
        }
    }
}
