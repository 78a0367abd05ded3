//! `orchestrator plot` through the real binary: the files are valid PNG and SVG, and
//! their sidecars record the series drawn, checked against the logs they came from.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::Bounded;
use common::{config, orchestrator, relative_error, run, scratch, succeed, write, Log};
use serde_json::Value;

fn plot(args: &[&str], inputs: &[&Path]) -> Output {
    orchestrator()
        .arg("plot")
        .args(inputs)
        .args(args)
        .bounded_output()
        .expect("orchestrator runs")
}

fn plot_ok(args: &[&str], inputs: &[&Path]) -> String {
    let out = plot(args, inputs);
    assert!(
        out.status.success(),
        "plot failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn plot_fails(args: &[&str], inputs: &[&Path]) -> String {
    let out = plot(args, inputs);
    assert_eq!(
        out.status.code(),
        Some(2),
        "plot should fail with exit code 2"
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A PNG's signature and IHDR size.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 33, "{} is too short", path.display());
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(
        &bytes[12..16],
        b"IHDR",
        "{}: first chunk is not IHDR",
        path.display()
    );
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

/// An SVG's text, checked to be one `<svg …>…</svg>` document.
fn svg_text(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let body = text.trim_start();
    let body = if body.starts_with("<?xml") {
        body.split_once("?>")
            .map_or(body, |(_, rest)| rest.trim_start())
    } else {
        body
    };
    assert!(
        body.starts_with("<svg"),
        "{} does not start with <svg",
        path.display()
    );
    assert!(
        text.trim_end().ends_with("</svg>"),
        "{} does not end with </svg>",
        path.display()
    );
    assert_eq!(text.matches("<svg").count(), 1);
    // The bundled font travels with the SVG, and its text asks for it.
    assert!(
        text.contains("@font-face") && text.contains("data:font/ttf;base64,"),
        "{}: no embedded font",
        path.display()
    );
    assert!(
        !text.contains("font-family=\"sans-serif\""),
        "{}: text in a system font",
        path.display()
    );
    text
}

fn sidecar(dir: &Path, name: &str) -> Value {
    let path = dir.join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("sidecar is JSON")
}

/// The figure's three files exist and are what they claim; returns the sidecar.
fn figure(dir: &Path, name: &str, size: (u32, u32)) -> Value {
    assert_eq!(
        png_size(&dir.join(format!("{name}.png"))),
        size,
        "{name}.png size"
    );
    let svg = svg_text(&dir.join(format!("{name}.svg")));
    let s = sidecar(dir, name);
    assert_eq!(
        s["files"],
        serde_json::json!([format!("{name}.png"), format!("{name}.svg")])
    );
    // The SVG holds the titles and legend texts the sidecar names (as text elements).
    assert!(
        svg.contains(&escape(s["title"].as_str().unwrap_or("?"))),
        "{name}.svg title"
    );
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn close(actual: &Value, expected: f64, what: &str) {
    let a = num(actual);
    let e = if expected == 0.0 {
        a.abs()
    } else {
        relative_error(a, expected)
    };
    assert!(e < 1e-12, "{what}: {a} vs {expected}");
}

/// A series' recorded facts against the log column it came from, after `scale`.
fn check_series(series: &Value, log: &Log, x: &str, y: &str, scale: f64) {
    let (xs, ys) = (log.column(x), log.column(y));
    assert_eq!(series["points"], xs.len(), "{y}: point count");
    close(&series["x_first"], xs[0], "x_first");
    close(&series["x_last"], *xs.last().expect("rows"), "x_last");
    close(&series["y_first"], ys[0] * scale, "y_first");
    close(
        &series["y_last"],
        ys.last().expect("rows") * scale,
        "y_last",
    );
    let min = ys.iter().copied().fold(f64::INFINITY, f64::min) * scale;
    let max = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max) * scale;
    let (min, max) = if scale < 0.0 { (max, min) } else { (min, max) };
    close(&series["y_min"], min, "y_min");
    close(&series["y_max"], max, "y_max");
    assert!(
        series["source"].as_str().is_some_and(|s| s.contains(y)),
        "source names {y}"
    );
}

fn runs(names: &[&str]) -> Vec<PathBuf> {
    names
        .iter()
        .map(|n| {
            let r = run(&config(n), &["--in-process", "--quiet"]);
            r.assert_ok();
            r.dir
        })
        .collect()
}

#[test]
fn signals_of_several_runs_overlay_as_variants() {
    let dirs = runs(&["hw1_step_30kph", "hw1_step_70kph"]);
    let out = scratch("plots-signals");
    let inputs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
    let printed = plot_ok(
        &[
            "--signals",
            "plant.beta,plant.gamma",
            "--out",
            out.to_str().unwrap_or(""),
        ],
        &inputs,
    );
    assert!(
        printed.contains("signals.png") && printed.contains(&format!("plots: {}", out.display()))
    );
    let s = figure(&out, "signals", (1200, 800));
    let panels = s["panels"].as_array().expect("panels");
    assert_eq!(panels.len(), 2, "one panel per signal");
    let to_deg = 180.0 / std::f64::consts::PI;
    for (panel, (signal, unit)) in panels
        .iter()
        .zip([("plant.beta", "deg"), ("plant.gamma", "deg/s")])
    {
        assert_eq!(panel["x_label"], "time [s]");
        assert_eq!(panel["y_label"], format!("{signal} [{unit}]"));
        let series = panel["series"].as_array().expect("series");
        let names: Vec<&str> = series.iter().filter_map(|x| x["name"].as_str()).collect();
        assert_eq!(
            names,
            ["hw1_step_30kph", "hw1_step_70kph"],
            "legend = scenario names"
        );
        for (x, dir) in series.iter().zip(&dirs) {
            check_series(x, &Log::read(&dir.join("log.csv")), "time", signal, to_deg);
        }
    }
    // The SVG carries the legend's names and the axis labels.
    let svg = svg_text(&out.join("signals.svg"));
    for text in [
        "hw1_step_30kph",
        "hw1_step_70kph",
        "time [s]",
        "plant.beta [deg]",
    ] {
        assert!(svg.contains(text), "no '{text}' in the SVG");
    }

    // --si keeps radians; --overlay puts both signals of one run in one axes; a single
    // run's figures go to its plots/ folder by default.
    plot_ok(
        &[
            "--signals",
            "beta,gamma",
            "--overlay",
            "--si",
            "--name",
            "states",
        ],
        &inputs[..1],
    );
    let default_dir = dirs[0].join("plots");
    let s = figure(&default_dir, "states", (1200, 800));
    let series = s["panels"][0]["series"].as_array().expect("series");
    assert_eq!(series.len(), 2);
    let log = Log::read(&dirs[0].join("log.csv"));
    check_series(&series[0], &log, "time", "plant.beta", 1.0);
    check_series(&series[1], &log, "time", "plant.gamma", 1.0);
    assert_eq!(
        s["panels"][0]["y_label"],
        "plant.beta [rad], plant.gamma [rad/s]"
    );

    // A trajectory with equal scales, PNG only, another size.
    let trajectory = scratch("plots-trajectory");
    plot_ok(
        &[
            "--signals",
            "plant.Y",
            "--x",
            "plant.X",
            "--equal-axes",
            "--format",
            "png",
            "--size",
            "800x800",
            "--out",
            trajectory.to_str().unwrap_or(""),
        ],
        &inputs,
    );
    assert_eq!(png_size(&trajectory.join("signals.png")), (800, 800));
    assert!(!trajectory.join("signals.svg").exists());
    let s = sidecar(&trajectory, "signals");
    assert_eq!(s["panels"][0]["equal_axes"], true);
    check_series(
        &s["panels"][0]["series"][1],
        &Log::read(&dirs[1].join("log.csv")),
        "plant.X",
        "plant.Y",
        1.0,
    );
}

#[test]
fn hw1_figure_set() {
    let dirs = runs(&[
        "hw1_step_30kph",
        "hw1_step_50kph",
        "hw1_lf_us2",
        "hw1_lf_os1",
    ]);
    let out = scratch("plots-hw1");
    let inputs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
    plot_ok(
        &["--homework", "hw1", "--out", out.to_str().unwrap_or("")],
        &inputs,
    );
    let to_deg = 180.0 / std::f64::consts::PI;
    // Item 1 (step steer by speed) and item 2 (l_f designs) each get β/γ and a trajectory.
    for (group, members, labels) in [
        ("hw1_step", &dirs[..2], ["hw1_step_30kph", "hw1_step_50kph"]),
        (
            "hw1_lf",
            &dirs[2..],
            [
                "hw1_lf_us2 (K_us = +2.00 deg/g)",
                "hw1_lf_os1 (K_us = -1.00 deg/g)",
            ],
        ),
    ] {
        let s = figure(&out, &format!("{group}_beta_gamma"), (1200, 800));
        let panels = s["panels"].as_array().expect("panels");
        assert_eq!(panels.len(), 2);
        assert_eq!(panels[0]["y_label"], "β [deg]");
        assert_eq!(panels[1]["y_label"], "γ [deg/s]");
        for (panel, signal) in panels.iter().zip(["plant.beta", "plant.gamma"]) {
            let series = panel["series"].as_array().expect("series");
            let names: Vec<&str> = series.iter().filter_map(|x| x["name"].as_str()).collect();
            assert_eq!(names, labels);
            for (x, dir) in series.iter().zip(members) {
                check_series(x, &Log::read(&dir.join("log.csv")), "time", signal, to_deg);
            }
        }
        // Equal scales fitted to the data: the figure is as high as the path's aspect
        // needs (a plot 60 to 1000 px high), not a mostly empty 1200 x 800.
        let size = sidecar(&out, &format!("{group}_trajectory"))["size_px"].clone();
        let (w, h) = (num(&size[0]), num(&size[1]));
        let t = figure(&out, &format!("{group}_trajectory"), (w as u32, h as u32));
        let (xr, yr) = (
            &t["panels"][0]["x_data_range"],
            &t["panels"][0]["y_data_range"],
        );
        let aspect = (num(&yr[1]) - num(&yr[0])) / (num(&xr[1]) - num(&xr[0]));
        let plot_height = (1020.0 * aspect).clamp(60.0, 1000.0);
        assert_eq!(w, 1200.0, "{group}");
        assert!(
            (h - (plot_height + 150.0)).abs() <= 1.0,
            "{group}: {h} px high"
        );
        assert!(h < 800.0, "{group}: flat paths get a low figure, {h} px");
        // The axes as drawn hold the path and, at equal scales, give Y no more room
        // than a 60 px strip needs: a flat path is not lost in a Y range many times its
        // own (the sine steers' 1.8 m once had 18 m).
        let (xv, yv) = (&t["panels"][0]["x_view"], &t["panels"][0]["y_view"]);
        assert!(
            num(&yv[0]) <= num(&yr[0]) && num(&yv[1]) >= num(&yr[1]),
            "{group}"
        );
        let (x_span, y_span) = (num(&xv[1]) - num(&xv[0]), num(&yv[1]) - num(&yv[0]));
        let data_y = num(&yr[1]) - num(&yr[0]);
        assert!(
            y_span <= (1.3 * data_y).max(0.1 * x_span),
            "{group}: Y drawn over {y_span} m for a path {data_y} m wide"
        );
        assert_eq!(t["panels"][0]["equal_axes"], true);
        assert_eq!(t["panels"][0]["x_label"], "X [m]");
        for (x, dir) in t["panels"][0]["series"]
            .as_array()
            .expect("series")
            .iter()
            .zip(members)
        {
            check_series(
                x,
                &Log::read(&dir.join("log.csv")),
                "plant.X",
                "plant.Y",
                1.0,
            );
        }
    }
    // The sine-steer paths are flat at equal scales: a stretched version is added, with
    // the legend (a legend would raise the strip's Y range), and the flat one says so.
    let flat = sidecar(&out, "hw1_lf_trajectory");
    assert!(flat["panels"][0]["legend_box"].is_null());
    assert_eq!(
        flat["panels"][0]["note"],
        "legend and Y stretched: hw1_lf_trajectory_stretched"
    );
    assert!(out.join("hw1_lf_trajectory_stretched.png").exists());
    assert_eq!(
        sidecar(&out, "hw1_lf_trajectory_stretched")["panels"][0]["equal_axes"],
        false
    );
}

#[test]
fn hw3_phase_portraits_mark_equilibria_and_converging_starts() {
    let dir = scratch("plots-hw3");
    let pp = dir.join("pp");
    let out = orchestrator()
        .args(["phase-plane", "configs/hw3_100kph_0deg.toml", "--out"])
        .arg(&pp)
        .bounded_output()
        .expect("orchestrator runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let figures = dir.join("figures");
    plot_ok(
        &["--homework", "hw3", "--out", figures.to_str().unwrap_or("")],
        &[&pp],
    );
    let s = figure(&figures, "hw3_100kph_0deg_phase_plane", (1600, 800));

    // What the analysis wrote: points per start, convergence, equilibria.
    let csv = Log::read(&pp.join("phase_plane.csv"));
    let starts = csv.column("start");
    let total = starts.iter().fold(0usize, |n, s| n.max(*s as usize + 1));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(pp.join("phase_plane.json")).expect("json"))
            .expect("json");
    let converged = num(&summary["converged"]) as usize;
    let equilibria = summary["equilibria"].as_array().expect("equilibria");
    assert!(title_has(
        &s,
        &format!("{converged} of {total} starts converge")
    ));

    let panels = s["panels"].as_array().expect("panels");
    assert_eq!(panels.len(), 2);
    // In degrees, as the time plots (`--si` keeps radians).
    assert_eq!(panels[0]["x_label"], "β [deg]");
    assert_eq!(panels[0]["y_label"], "dβ/dt [deg/s]");
    assert_eq!(panels[1]["y_label"], "γ [deg/s]");
    let to_deg = 180.0 / std::f64::consts::PI;
    for (panel, y_column) in panels.iter().zip(["beta_dot", "gamma"]) {
        let series = panel["series"].as_array().expect("series");
        let lines: Vec<&Value> = series.iter().filter(|x| x["style"] == "line").collect();
        assert_eq!(lines.len(), total, "one line per start");
        // Each trajectory carries direction arrows.
        assert!(lines.iter().all(|l| l["arrows"] == true));
        // The legend covers no drawn point (above the grid's range if need be).
        assert_eq!(panel["legend_box"]["points_under"], 0, "{}", panel["title"]);
        // Some start converges here: no "nothing converges" caption.
        assert!(
            converged > 0 && panel["note"].is_null(),
            "{}",
            panel["note"]
        );
        let ys: Vec<f64> = csv.column(y_column).iter().map(|v| v * to_deg).collect();
        let betas: Vec<f64> = csv.column("beta").iter().map(|v| v * to_deg).collect();
        for line in &lines {
            let start = num(&line["info"]["start"]) as usize;
            let rows: Vec<usize> = (0..starts.len())
                .filter(|&r| starts[r] as usize == start)
                .collect();
            assert_eq!(line["points"], rows.len(), "points of start {start}");
            close(&line["x_first"], betas[rows[0]], "β at the start");
            close(
                &line["y_last"],
                ys[*rows.last().expect("rows")],
                "last point",
            );
            let converges = !summary["starts"][start]["converged_to"].is_null();
            assert_eq!(line["info"]["converges"], converges, "start {start}");
            let name = line["name"].as_str().unwrap_or("");
            assert_eq!(name.starts_with("converges"), converges, "{name}");
        }
        // One legend entry per class, drawn under the converging ones.
        assert_eq!(
            lines.iter().filter(|l| l["legend"] == true).count(),
            if converged == 0 || converged == total {
                1
            } else {
                2
            }
        );
        let n_converging = lines
            .iter()
            .filter(|l| l["info"]["converges"] == true)
            .count();
        assert_eq!(n_converging, converged);
        assert!(lines[..total - converged]
            .iter()
            .all(|l| l["info"]["converges"] == false));
        // The equilibria, one marker each, at (β*, 0) and (β*, γ*).
        let markers: Vec<&Value> = series
            .iter()
            .filter(|x| x["style"] == "markers" && x["name"] != "starts")
            .collect();
        assert_eq!(markers.len(), equilibria.len());
        // The converging trajectories are drawn over the markers: one that ends in its
        // equilibrium is not hidden under it.
        let position = |pick: &dyn Fn(&Value) -> bool| -> Vec<usize> {
            (0..series.len()).filter(|&i| pick(&series[i])).collect()
        };
        let marker_at = position(&|x| x["style"] == "markers");
        let converging_at = position(&|x| x["info"]["converges"] == true);
        assert!(
            converging_at
                .iter()
                .all(|c| marker_at.iter().all(|m| c > m)),
            "converging {converging_at:?}, markers {marker_at:?}"
        );
        for (m, e) in markers.iter().zip(equilibria) {
            close(&m["x_first"], num(&e["state"][0]) * to_deg, "β*");
            let y = if y_column == "gamma" {
                num(&e["state"][1]) * to_deg
            } else {
                0.0
            };
            close(&m["y_first"], y, "equilibrium y");
            assert!(
                m["name"]
                    .as_str()
                    .is_some_and(|n| n.starts_with("stable focus")),
                "{}",
                m["name"]
            );
        }
    }
    // `--si` keeps the logged radians.
    let si = dir.join("figures-si");
    plot_ok(
        &[
            "--homework",
            "hw3",
            "--si",
            "--out",
            si.to_str().unwrap_or(""),
        ],
        &[&pp],
    );
    let s = sidecar(&si, "hw3_100kph_0deg_phase_plane");
    assert_eq!(s["panels"][0]["x_label"], "β [rad]");
    assert_eq!(s["panels"][1]["y_label"], "γ [rad/s]");
}

#[test]
fn a_phase_plane_where_nothing_converges_says_so() {
    let dir = scratch("plots-hw4-pp");
    let pp = dir.join("pp");
    succeed(
        orchestrator()
            .args(["phase-plane", "configs/hw4_phase_plane_s1.toml", "--out"])
            .arg(&pp),
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(pp.join("phase_plane.json")).unwrap())
            .unwrap();
    assert_eq!(summary["converged"], 0, "the premise: no start converges");
    let figures = dir.join("figures");
    plot_ok(
        &["--homework", "hw4", "--out", figures.to_str().unwrap_or("")],
        &[&pp],
    );
    let s = sidecar(&figures, "hw4_phase_plane_s1_phase_plane");
    for panel in s["panels"].as_array().unwrap() {
        assert!(
            panel["note"]
                .as_str()
                .is_some_and(|n| n.starts_with("none of the 169 starts converges")),
            "{}",
            panel["note"]
        );
    }
}

#[test]
fn identical_variants_stay_visible_and_the_legend_says_so() {
    // The seed's linear equivalent control spins the car the same way on both surfaces.
    let dir = scratch("plots-identical");
    let out = orchestrator()
        .arg("sweep")
        .arg(config("hw4_linear_sweep"))
        .arg("--out")
        .arg(&dir)
        .bounded_output()
        .unwrap();
    assert!(
        out.status.code() == Some(0) || out.status.code() == Some(4),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = sidecar(&dir.join("plots"), "hw4_signals");
    let panels = s["panels"].as_array().unwrap();
    let beta = panels
        .iter()
        .find(|p| p["title"] == "body slip angle")
        .expect("a β panel");
    let series = beta["series"].as_array().unwrap();
    // Legend labels are the variants, without the sweep's name.
    assert_eq!(series[0]["name"], "s1_linear");
    assert_eq!(series[1]["name"], "s2_linear");
    // Drawn so that both show: the first wide and solid, the second narrower, dashed.
    assert_eq!(series[0]["style"], "line");
    assert_eq!(series[1]["style"], "dashed line");
    assert!(num(&series[0]["width"]) > num(&series[1]["width"]));
    assert!(series[0]["identical_to"].is_null());
    assert_eq!(series[1]["identical_to"], "s1_linear");
    assert_eq!(
        series[1]["legend_text"],
        "s2_linear (identical to s1_linear)"
    );
    // Where the two differ (the mode switches), nothing is said.
    let mode = panels
        .iter()
        .find(|p| {
            p["title"]
                .as_str()
                .is_some_and(|t| t.starts_with("control mode"))
        })
        .expect("a mode panel");
    let a = Log::read(&dir.join("s1_linear/log.csv")).column("controller.mode");
    let b = Log::read(&dir.join("s2_linear/log.csv")).column("controller.mode");
    assert_eq!(mode["series"][1]["identical_to"].is_null(), a != b);
}

fn title_has(sidecar: &Value, text: &str) -> bool {
    sidecar["title"].as_str().is_some_and(|t| t.contains(text))
}

#[test]
fn bad_inputs_are_errors_naming_the_file_and_column() {
    let dirs = runs(&["hw1_step_30kph"]);
    let log = dirs[0].join("log.csv");
    let e = plot_fails(&["--signals", "plant.nope"], &[&dirs[0]]);
    assert!(
        e.contains(&log.display().to_string()) && e.contains("no column 'plant.nope'"),
        "{e}"
    );
    let e = plot_fails(
        &["--signals", "plant.beta", "--x", "plant.time_warp"],
        &[&dirs[0]],
    );
    assert!(e.contains("no column 'plant.time_warp'"), "{e}");

    let scratch_dir = scratch("plots-bad");
    let garbled = write(
        &scratch_dir,
        "log.csv",
        "time [s],plant.beta [rad]\n0,0\n0.001,zero\n",
    );
    let e = plot_fails(&["--signals", "plant.beta"], &[&garbled]);
    assert!(
        e.contains(&format!(
            "{}:3: column 'plant.beta': 'zero'",
            garbled.display()
        )),
        "{e}"
    );
    let short = write(&scratch_dir, "short.csv", "time [s],plant.beta [rad]\n0\n");
    let e = plot_fails(&["--signals", "plant.beta"], &[&short]);
    assert!(e.contains("short.csv:2: 1 cells"), "{e}");
    let e = plot_fails(
        &["--signals", "plant.beta"],
        &[&scratch_dir.join("missing")],
    );
    assert!(e.contains("missing") && e.contains("no such file"), "{e}");
    let e = plot_fails(&["--homework", "hw9"], &[&dirs[0]]);
    assert!(
        e.contains("unknown homework 'hw9'") && e.contains("hw1"),
        "{e}"
    );
    let e = plot_fails(&["--homework", "hw3"], &[&dirs[0]]);
    assert!(e.contains("phase-plane"), "{e}");
    let e = plot_fails(&["--signals", "plant.beta", "--format", "gif"], &[&dirs[0]]);
    assert!(e.contains("unknown format 'gif'"), "{e}");
    let ambiguous = write(&scratch_dir, "two.csv", "time [s],a.x [m],b.x [m]\n0,1,2\n");
    let e = plot_fails(&["--signals", "x"], &[&ambiguous]);
    assert!(e.contains("ambiguous") && e.contains("a.x, b.x"), "{e}");
}

#[test]
fn hw5_figures_without_a_car_ahead_and_with_whole_gears() {
    let dirs = runs(&["hw5_speed", "hw5_follow"]);
    let out = scratch("plots-hw5");
    let mut inputs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
    inputs.sort();
    plot_ok(
        &["--homework", "hw5", "--out", out.to_str().unwrap_or("")],
        &inputs,
    );
    let titles = |s: &Value| -> Vec<String> {
        s["panels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["title"].as_str().unwrap_or("").to_string())
            .collect()
    };
    // Problem 1 has no preceding vehicle: no clearance panel (0 m would read like a
    // collision), no v_p, and the title says why, without an internal message.
    let speed = sidecar(&out, "hw5_speed_signals");
    assert!(
        title_has(&speed, "(no preceding vehicle)"),
        "{}",
        speed["title"]
    );
    assert!(!titles(&speed).contains(&"clearance".to_string()));
    for p in speed["panels"].as_array().unwrap() {
        assert!(p["note"].is_null(), "{}: {}", p["title"], p["note"]);
    }
    // Problem 2 follows a car: clearance and v_p are there.
    let follow = sidecar(&out, "hw5_follow_signals");
    assert!(!title_has(&follow, "no preceding vehicle"));
    assert!(titles(&follow).contains(&"clearance".to_string()));
    // The gear is whole numbers: ticks only there.
    for s in [&speed, &follow] {
        let gear = s["panels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["title"] == "gear")
            .expect("a gear panel");
        assert_eq!(gear["integer_y"], true);
    }
    // No tick between two gears (the other panels have no tick at x.5 either).
    let svg = std::fs::read_to_string(out.join("hw5_speed_signals.svg")).unwrap();
    for half in ["\n2.5\n", "\n3.5\n", "\n4.5\n", "\n5.5\n"] {
        assert!(!svg.contains(half), "a tick at {}", half.trim());
    }
    assert!(
        svg.contains("\n4\n") && svg.contains("\n5\n"),
        "whole gear ticks"
    );
}

#[test]
fn legends_sit_where_no_data_is() {
    // HW4's open loop, s1 and s2: the yaw rates fill every corner of their panel.
    let dir = scratch("plots-legends");
    let out = orchestrator()
        .arg("sweep")
        .arg(config("hw4_sweep"))
        .arg("--out")
        .arg(&dir)
        .bounded_output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0) | Some(4)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = sidecar(&dir.join("plots"), "hw4_signals");
    let panels = s["panels"].as_array().unwrap();
    for p in panels {
        assert_eq!(p["legend_box"]["points_under"], 0, "{}", p["title"]);
    }
    // Checked against the logs for the yaw-rate panel: no γ or γ_des point of any run
    // lies under its legend (where every corner had some, the view was raised).
    let yaw = panels
        .iter()
        .find(|p| {
            p["title"]
                .as_str()
                .is_some_and(|t| t.starts_with("yaw rate"))
        })
        .expect("a yaw-rate panel");
    // γ_des in its own colour and dash, no run's: once, as every run has the same.
    let series = yaw["series"].as_array().unwrap();
    let desired: Vec<&Value> = series
        .iter()
        .filter(|x| x["name"].as_str().is_some_and(|n| n.contains("γ_des")))
        .collect();
    assert_eq!(desired.len(), 1, "{desired:?}");
    assert_eq!(desired[0]["color"], serde_json::json!([0, 0, 0]));
    assert_eq!(desired[0]["style"], "dotted line");
    assert!(series
        .iter()
        .filter(|x| x["name"] != desired[0]["name"])
        .all(|x| x["color"] != desired[0]["color"]));
    assert_eq!(
        series.iter().filter(|x| x["legend"] == true).count(),
        series.len(),
        "one entry per run and one for γ_des"
    );
    let legend = &yaw["legend_box"];
    let (x0, x1) = (num(&legend["x"][0]), num(&legend["x"][1]));
    let (y0, y1) = (num(&legend["y"][0]), num(&legend["y"][1]));
    let to_deg = 180.0 / std::f64::consts::PI;
    for variant in ["open", "s1", "s2"] {
        let log = Log::read(&dir.join(variant).join("log.csv"));
        let time = log.column("time");
        for column in ["plant.gamma", "controller.gamma_des"] {
            if !log.header.iter().any(|h| h.starts_with(column)) {
                continue;
            }
            for (t, v) in time.iter().zip(log.column(column)) {
                let v = v * to_deg;
                assert!(
                    !(*t >= x0 && *t <= x1 && v >= y0 && v <= y1),
                    "{variant} {column} at t = {t}: {v} deg/s under the legend {legend}"
                );
            }
        }
    }
}
