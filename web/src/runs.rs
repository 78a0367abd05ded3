//! The runs folder as the page reads it: the runs in it, a run's summary and files, the
//! columns of its log. Every path the page names is relative to the folder and is
//! resolved by [`RunsFolder::resolve`], the one place that decides what may be read: no
//! `..`, no absolute path, and nothing whose real path (symlinks followed) is outside.

use std::io::{BufRead, BufReader};
use std::path::{Component, Path, PathBuf};

use serde_json::{json, Value};

use crate::Reject;

/// Folders below the root looked into for runs (`runs/<scenario>/<stamp>/` is two;
/// a sweep's variants are deeper).
const MAX_DEPTH: usize = 5;
/// Runs listed, at most (the newest first).
const MAX_RUNS: usize = 2000;
/// Files listed of one run, at most.
const MAX_FILES: usize = 500;
/// Points per column a log is reduced to, at most.
pub const MAX_POINTS: usize = 20_000;

pub struct RunsFolder {
    root: PathBuf,
}

impl RunsFolder {
    /// The folder `root`, which must exist.
    pub fn open(root: &Path) -> std::io::Result<RunsFolder> {
        let root = root.canonicalize().map_err(|e| {
            std::io::Error::new(e.kind(), format!("the runs folder {}: {e}", root.display()))
        })?;
        if !root.is_dir() {
            return Err(std::io::Error::other(format!(
                "the runs folder {} is not a folder",
                root.display()
            )));
        }
        Ok(RunsFolder { root })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The real path of `relative` inside the folder.
    pub fn resolve(&self, relative: &str) -> Result<PathBuf, Reject> {
        let path = Path::new(relative);
        if relative.contains('\0') || relative.contains('\\') {
            return Err(Reject::bad(format!("path {relative:?}: bad character")));
        }
        for part in path.components() {
            match part {
                Component::Normal(_) | Component::CurDir => {}
                Component::ParentDir => {
                    return Err(Reject::bad(format!("path {relative:?}: \"..\" is refused")))
                }
                Component::RootDir | Component::Prefix(_) => {
                    return Err(Reject::bad(format!(
                        "path {relative:?}: give it relative to the runs folder"
                    )))
                }
            }
        }
        let real = self
            .root
            .join(path)
            .canonicalize()
            .map_err(|_| Reject::not_found(format!("no {relative:?} in the runs folder")))?;
        if !real.starts_with(&self.root) {
            return Err(Reject::forbidden(format!(
                "{relative:?} leads outside the runs folder (a symlink)"
            )));
        }
        Ok(real)
    }

    fn relative(&self, path: &Path) -> String {
        path.strip_prefix(&self.root)
            .unwrap_or(path)
            .to_string_lossy()
            .into_owned()
    }

    /// Every run below the root (a folder with a `summary.json`), newest first.
    pub fn list(&self) -> Value {
        let mut found = Vec::new();
        let mut stack = vec![(self.root.clone(), 0)];
        while let Some((dir, depth)) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for entry in entries.flatten() {
                // Not followed: a symlinked folder may lead out.
                let Ok(kind) = entry.file_type() else {
                    continue;
                };
                if !kind.is_dir() {
                    continue;
                }
                let path = entry.path();
                if path.join(SUMMARY).is_file() {
                    found.push(path.clone());
                }
                if depth + 1 < MAX_DEPTH {
                    stack.push((path, depth + 1));
                }
            }
        }
        let modified = |p: &PathBuf| {
            std::fs::metadata(p.join(SUMMARY))
                .and_then(|m| m.modified())
                .ok()
        };
        found.sort_by_key(|p| std::cmp::Reverse(modified(p)));
        let total = found.len();
        let runs: Vec<Value> = found
            .iter()
            .take(MAX_RUNS)
            .map(|dir| {
                let summary = read_summary(dir).unwrap_or(Value::Null);
                let verdicts = summary.get("verdicts").and_then(Value::as_array);
                let count = |status: &str| {
                    verdicts.map_or(0, |v| {
                        v.iter()
                            .filter(|o| o.get("status").and_then(Value::as_str) == Some(status))
                            .count()
                    })
                };
                json!({
                    "path": self.relative(dir),
                    "scenario": summary.get("scenario"),
                    "status": summary.get("status"),
                    "simulated_time_s": summary.get("simulated_time_s"),
                    "wall_time_s": summary.get("wall_time_s"),
                    "verdicts_passed": count("pass"),
                    "verdicts_failed": count("fail"),
                    "has_log": dir.join(LOG).is_file(),
                })
            })
            .collect();
        json!({"root": self.root.display().to_string(), "runs": runs, "total": total})
    }

    /// A run: its summary, its files (figures and parameters among them).
    pub fn run(&self, relative: &str) -> Result<Value, Reject> {
        let dir = self.resolve(relative)?;
        let summary = read_summary(&dir)
            .map_err(|e| Reject::not_found(format!("{relative:?} is not a run: {e}")))?;
        let mut files = Vec::new();
        let mut stack = vec![(dir.clone(), 0)];
        while let Some((d, depth)) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&d) else {
                continue;
            };
            for entry in entries.flatten() {
                let Ok(kind) = entry.file_type() else {
                    continue;
                };
                let path = entry.path();
                if kind.is_dir() && depth < 2 {
                    stack.push((path, depth + 1));
                } else if kind.is_file() && files.len() < MAX_FILES {
                    let size = entry.metadata().map_or(0, |m| m.len());
                    files.push(json!({"path": self.relative(&path), "size": size}));
                }
            }
        }
        files.sort_by(|a, b| a["path"].as_str().cmp(&b["path"].as_str()));
        Ok(json!({
            "path": self.relative(&dir),
            "summary": summary,
            "files": files,
            "columns": log_columns(&dir.join(LOG)).unwrap_or_default(),
        }))
    }

    /// Columns `wanted` (by header text) of a run's log.csv, against its time, reduced
    /// to at most `points` (min/max per bucket).
    pub fn log(&self, relative: &str, wanted: &[String], points: usize) -> Result<Value, Reject> {
        let dir = self.resolve(relative)?;
        let path = dir.join(LOG);
        let file = std::fs::File::open(&path)
            .map_err(|e| Reject::not_found(format!("{relative:?} has no log: {e}")))?;
        let mut lines = BufReader::new(file).lines();
        let header = match lines.next() {
            Some(Ok(h)) => h,
            _ => return Err(Reject::not_found(format!("{relative:?}: the log is empty"))),
        };
        let columns: Vec<&str> = header.split(',').collect();
        let mut picked = Vec::new();
        for name in wanted {
            let i = columns
                .iter()
                .position(|c| c == name)
                .ok_or_else(|| Reject::not_found(format!("{relative:?}: no column {name:?}")))?;
            picked.push(i);
        }
        let mut t = Vec::new();
        let mut v: Vec<Vec<f64>> = vec![Vec::new(); picked.len()];
        for line in lines {
            let line = line.map_err(|e| Reject::server(format!("{relative:?}: {e}")))?;
            let cells: Vec<&str> = line.split(',').collect();
            let number = |i: usize| {
                cells
                    .get(i)
                    .and_then(|c| c.trim().parse::<f64>().ok())
                    .unwrap_or(f64::NAN)
            };
            t.push(number(0));
            for (column, &i) in v.iter_mut().zip(&picked) {
                column.push(number(i));
            }
        }
        let (t, v) = reduce(&t, &v, points.clamp(2, MAX_POINTS));
        Ok(json!({"path": self.relative(&dir), "columns": wanted, "t": t, "v": v}))
    }
}

const SUMMARY: &str = engine::run_dir::SUMMARY_FILE;
const LOG: &str = engine::run_dir::LOG_FILE;

fn read_summary(dir: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(dir.join(SUMMARY)).map_err(|e| e.to_string())?;
    serde_json::from_str(&text).map_err(|e| format!("{SUMMARY}: {e}"))
}

fn log_columns(path: &Path) -> std::io::Result<Vec<String>> {
    let mut header = String::new();
    BufReader::new(std::fs::File::open(path)?).read_line(&mut header)?;
    Ok(header.trim_end().split(',').map(str::to_string).collect())
}

/// At most `points` points of `(t, v)`: min and max of each bucket, in the order they
/// came, so that no peak is lost.
pub fn reduce(t: &[f64], v: &[Vec<f64>], points: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    if t.len() <= points {
        return (t.to_vec(), v.to_vec());
    }
    let per = t.len().div_ceil(points / 2);
    let mut out_t = Vec::with_capacity(points);
    let mut out_v: Vec<Vec<f64>> = vec![Vec::with_capacity(points); v.len()];
    for start in (0..t.len()).step_by(per) {
        let end = (start + per).min(t.len());
        out_t.push(t[start]);
        out_t.push(t[end - 1]);
        for (column, out) in v.iter().zip(&mut out_v) {
            let slice = &column[start..end];
            let lo = argmin(slice);
            let hi = argmax(slice);
            let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
            out.push(slice[a]);
            out.push(slice[b]);
        }
    }
    (out_t, out_v)
}

fn argmin(x: &[f64]) -> usize {
    (0..x.len())
        .min_by(|&a, &b| x[a].total_cmp(&x[b]))
        .unwrap_or(0)
}

fn argmax(x: &[f64]) -> usize {
    (0..x.len())
        .max_by(|&a, &b| x[a].total_cmp(&x[b]))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_stay_inside_the_folder() {
        let base = std::env::temp_dir().join(format!("web-runs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        let root = base.join("runs");
        std::fs::create_dir_all(root.join("a/b")).unwrap();
        std::fs::write(root.join("a/b/summary.json"), "{}").unwrap();
        std::fs::write(base.join("secret"), "no").unwrap();
        std::os::unix::fs::symlink(base.join("secret"), root.join("a/out")).unwrap();
        let folder = RunsFolder::open(&root).unwrap();
        assert!(folder.resolve("a/b/summary.json").is_ok());
        for (path, status) in [
            ("../secret", 400),
            ("a/../../secret", 400),
            ("/etc/passwd", 400),
            ("a/out", 403),
            ("a/none", 404),
        ] {
            let e = folder.resolve(path).unwrap_err();
            assert_eq!(e.status, status, "{path}: {}", e.message);
        }
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn a_reduced_log_keeps_its_peaks() {
        let t: Vec<f64> = (0..10_000).map(|i| i as f64).collect();
        let mut x = vec![0.0; 10_000];
        x[4321] = 5.0;
        x[7777] = -3.0;
        let (rt, rv) = reduce(&t, &[x], 100);
        assert!(rt.len() <= 100, "{}", rt.len());
        assert!(rv[0].contains(&5.0) && rv[0].contains(&-3.0));
        // Times stay in order.
        assert!(rt.windows(2).all(|w| w[0] <= w[1]));
    }
}
