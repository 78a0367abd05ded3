//! The config loader under generated input: ten thousand mutations of the shipped
//! configs, each of which must load or be refused with errors — never panic, never hang.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use scenario::document::Document;
use scenario::Scenario;

/// xorshift64: deterministic, so a failure is reproducible from its iteration number.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

const VALUES: &[&str] = &[
    "",
    "0",
    "-0.0",
    "1e400",
    "-1e309",
    "nan",
    "inf",
    "-inf",
    "1e-320",
    "9223372036854775807",
    "-1",
    "\"\"",
    "\"x\"",
    "\"s1\"",
    "\"../../../../dev/zero\"",
    "\"/dev/zero\"",
    "true",
    "[]",
    "{}",
    "[[]]",
    "[[1, 2], [3]]",
    "[[0, 0], [0, 1]]",
    "[1, \"a\"]",
    "{ value = 1, unit = \"furlong\" }",
    "{ value = \"a\", unit = 3 }",
    "{ units = [\"s\"], rows = [[1, 2]] }",
    "\"plant.beta -> plant.beta\"",
    "[\"driver.delta_f -> driver.delta_f\"]",
    "1979-05-27",
    "'''",
    "[[run]]",
    "{ a = { b = { c = 1 } } }",
];

const KEYS: &[&str] = &[
    "kind",
    "m",
    "v_x_kph",
    "v_x_deg",
    "C_f_axle",
    "start",
    "extends",
    "connections",
    "stop_time",
    "step_size",
    "step_timeout",
    "hosting",
    "wait",
    "cpus",
    "realtime_factor",
    "form",
    "table",
    "parameters_from",
    "phase_plane",
    "beta_spacing",
    "horizon",
    "newton_grid",
    "signals",
    "sat_table",
    "design",
    "K_us_target_deg_per_g",
    "stiffness_sum",
    "i_s",
    "substeps",
    "preceding_vehicle",
    "gear_ratios",
    "components.x.kind",
    "log",
];

fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..1 + rng.below(3) {
        let n = lines.len().max(1);
        let i = rng.below(n);
        match rng.below(8) {
            0 if !lines.is_empty() => {
                lines.remove(i);
            }
            1 if !lines.is_empty() => {
                let copy = lines[i].clone();
                lines.insert(i, copy);
            }
            2 if !lines.is_empty() => {
                // Replace a value.
                if let Some((key, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{key}= {}", rng.pick(VALUES));
                }
            }
            3 => {
                let line = format!("{} = {}", rng.pick(KEYS), rng.pick(VALUES));
                lines.insert(i.min(lines.len()), line);
            }
            4 => {
                let header = format!(
                    "[components.{}]",
                    rng.pick(&["plant", "driver", "x", "controller", "start"])
                );
                lines.insert(i.min(lines.len()), header);
            }
            5 if lines.len() > 1 => {
                let j = rng.below(lines.len());
                lines.swap(i, j);
            }
            6 if !lines.is_empty() => {
                // Cut a line short.
                let line = &lines[i];
                let cut = rng.below(line.len() + 1);
                let cut = (0..=cut)
                    .rev()
                    .find(|&c| line.is_char_boundary(c))
                    .unwrap_or(0);
                lines[i] = line[..cut].to_string();
            }
            _ if !lines.is_empty() => {
                let noise = rng.pick(&[
                    "=", "[", "]", "{", "}", "\"", ",", ".", "#", "->", "\u{feff}", "é",
                ]);
                let line = &mut lines[i];
                let at = rng.below(line.len() + 1);
                let at = (0..=at)
                    .rev()
                    .find(|&c| line.is_char_boundary(c))
                    .unwrap_or(0);
                line.insert_str(at, noise);
            }
            _ => {}
        }
    }
    lines.join("\n")
}

fn shipped_configs() -> Vec<(PathBuf, String)> {
    let _ = crate::kinds::register_all();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let mut found: Vec<(PathBuf, String)> = std::fs::read_dir(&dir)
        .expect("configs/")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect();
    found.sort();
    found
}

#[test]
fn ten_thousand_generated_configs_load_or_are_refused() {
    let seeds = shipped_configs();
    assert!(seeds.len() >= 20);
    let mut rng = Rng(0x0dd_ba11_c0ff_ee42);
    let started = Instant::now();
    let (mut accepted, mut refused) = (0, 0);
    for iteration in 0..10_000 {
        let (path, text) = rng.pick(&seeds).clone();
        let mutated = mutate(&mut rng, &text);
        let one = Instant::now();
        let outcome = std::panic::catch_unwind(|| match Document::parse(&path, &mutated) {
            Ok(document) => Scenario::from_document(&document).is_ok(),
            Err(_) => false,
        });
        match outcome {
            Ok(true) => accepted += 1,
            Ok(false) => refused += 1,
            Err(_) => panic!(
                "iteration {iteration} panicked on {}:\n{mutated}",
                path.display()
            ),
        }
        assert!(
            one.elapsed() < Duration::from_secs(2),
            "iteration {iteration} took {:?}:\n{mutated}",
            one.elapsed()
        );
    }
    assert!(
        accepted > 100 && refused > 1000,
        "accepted {accepted}, refused {refused}"
    );
    assert!(started.elapsed() < Duration::from_secs(120));
}

#[test]
fn every_shipped_config_is_valid() {
    for (path, _) in shipped_configs() {
        if let Err(e) = Scenario::load(&path) {
            panic!("{}: {e}", path.display());
        }
    }
}
