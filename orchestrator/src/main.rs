//! `orchestrator`: the co-simulation master of the bench. See `cli` for the commands.

mod cli;
#[cfg(test)]
mod config_fuzz;
mod kinds;

fn main() {
    // Like any Unix tool: `orchestrator describe | head` ends quietly, not with a panic.
    hosting::signals::default_sigpipe();
    // Everything a run writes (its folder, what each component was given, its shared
    // memory) is for this user only.
    nix::sys::stat::umask(nix::sys::stat::Mode::from_bits_truncate(0o077));
    let code = cli::main();
    std::process::exit(code);
}
