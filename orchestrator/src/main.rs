//! `orchestrator`: the co-simulation master of the bench. See `cli` for the commands.

mod analysis;
mod bench;
mod cli;
mod config;
mod encoding;
mod execution;
mod hosting;
mod master;
mod observers;
mod params_file;
mod plots;
mod registry;
mod report;
mod run_dir;
mod signals;
mod sweep;

fn main() {
    std::process::exit(cli::main());
}
