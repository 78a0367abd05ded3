//! The run summary: `summary.json` in the run folder, and the same figures printed.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::latency::Percentiles;

#[derive(Debug, Clone, Serialize)]
pub struct ComponentSummary {
    pub name: String,
    pub kind: &'static str,
    pub role: &'static str,
    /// Process id under process hosting.
    pub pid: Option<u32>,
    /// Design results and other calculated parameters, SI.
    pub calculated_parameters: BTreeMap<String, f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub scenario: String,
    pub config_file: String,
    /// SHA-256 over the config file and every base it extends.
    pub config_hash: String,
    pub hosting: &'static str,
    /// `completed`, `failed` or `interrupted`.
    pub status: &'static str,
    pub error: Option<String>,
    pub start_time_s: f64,
    pub step_size_s: f64,
    pub steps_planned: u64,
    /// Steps whose every signal was logged (the log has this many rows).
    pub rows_logged: u64,
    pub simulated_time_s: f64,
    pub wall_time_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// Exchange time of each step, all components together.
    pub step_latency: Percentiles,
    pub components: Vec<ComponentSummary>,
    pub log_file: String,
}

impl Summary {
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        std::fs::write(path, text + "\n")
    }

    /// A few lines for the terminal.
    pub fn text(&self) -> String {
        let l = &self.step_latency;
        let mut out = format!(
            "scenario   {} ({})\nstatus     {}\nsteps      {} of {} logged, h = {} s, {} s simulated\nwall time  {:.3} s, real-time factor {:.1}\nstep time  p50 {:.1} us, p99 {:.1} us, max {:.1} us ({})\n",
            self.scenario,
            self.hosting,
            self.status,
            self.rows_logged,
            self.steps_planned + 1,
            self.step_size_s,
            self.simulated_time_s,
            self.wall_time_s,
            self.real_time_factor,
            l.p50_us,
            l.p99_us,
            l.max_us,
            self.hosting
        );
        for c in &self.components {
            if !c.calculated_parameters.is_empty() {
                let values: Vec<String> = c
                    .calculated_parameters
                    .iter()
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect();
                out.push_str(&format!("{:<10} {}\n", c.name, values.join(", ")));
            }
        }
        out
    }
}
