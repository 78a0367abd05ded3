//! Puts the git commit the orchestrator is built from into `--version`
//! (`BENCH_GIT_COMMIT`): `git rev-parse --short HEAD` when this is a git checkout with git
//! installed, "unknown" otherwise (a tarball builds all the same). A `BENCH_GIT_COMMIT`
//! in the build's environment is taken as it is and git is not watched: every commit
//! would otherwise rebuild all of this package's test binaries (minutes on 2 cores).

use std::path::PathBuf;
use std::process::Command;

/// `git ARGS` in this crate's folder: its trimmed output, or `None` on any failure.
fn git(args: &[&str]) -> Option<String> {
    let output = Command::new("git")
        .args(args)
        .current_dir(manifest_dir())
        .output()
        .ok()?;
    let text = String::from_utf8(output.stdout).ok()?;
    let text = text.trim();
    (output.status.success() && !text.is_empty()).then(|| text.to_string())
}

fn manifest_dir() -> PathBuf {
    PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| ".".into()))
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=BENCH_GIT_COMMIT");
    if let Some(given) = std::env::var("BENCH_GIT_COMMIT")
        .ok()
        .filter(|c| !c.is_empty())
    {
        println!("cargo:rustc-env=BENCH_GIT_COMMIT={given}");
        return;
    }
    let commit = git(&["rev-parse", "--short", "HEAD"]);
    if commit.is_some() {
        // HEAD moves on a checkout; the branch it names moves on a commit (in a
        // worktree both live in git's own folders, which --git-path finds).
        let mut watched = vec!["HEAD".to_string(), "packed-refs".to_string()];
        if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
            watched.push(branch);
        }
        for name in watched {
            if let Some(path) = git(&["rev-parse", "--git-path", &name]) {
                let path = manifest_dir().join(path);
                if path.exists() {
                    println!("cargo:rerun-if-changed={}", path.display());
                }
            }
        }
    }
    println!(
        "cargo:rustc-env=BENCH_GIT_COMMIT={}",
        commit.as_deref().unwrap_or("unknown")
    );
}
