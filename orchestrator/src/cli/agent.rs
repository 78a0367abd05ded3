//! `orchestrator agent`: serves runs of other machines (see `docs/REMOTE.md`).

use std::path::PathBuf;

use super::common::EXIT_CONFIG;

#[derive(Debug, Clone, clap::Args)]
pub struct AgentArgs {
    /// The one zenoh locator to listen on: tls/ADDRESS:PORT (mutual TLS, needs
    /// --certificate, --key and --ca), or tcp/ADDRESS:PORT with --insecure. Nothing else
    /// is bound: no multicast scouting, no other interface.
    #[arg(long, value_name = "LOCATOR")]
    listen: String,
    /// This agent's certificate (PEM), shown to the runs.
    #[arg(long, value_name = "FILE")]
    certificate: Option<PathBuf>,
    /// Its private key (PEM).
    #[arg(long, value_name = "FILE")]
    key: Option<PathBuf>,
    /// The authority a run's certificate must be signed by (PEM): a peer without such a
    /// certificate gets no session, nothing started and no sample.
    #[arg(long, value_name = "FILE")]
    ca: Option<PathBuf>,
    /// Listen on tcp/ without authentication or encryption: anyone who reaches the port
    /// may start the allowed kinds and read their samples. Only for a private cable or a
    /// test between network namespaces.
    #[arg(long)]
    insecure: bool,
    /// The component kinds this agent runs (comma-separated); any other is refused.
    #[arg(
        long,
        value_name = "KIND[,KIND…]",
        value_delimiter = ',',
        required = true
    )]
    allow: Vec<String>,
    /// Where each run gets its private folder (0700); default: the user's runtime folder
    /// ($XDG_RUNTIME_DIR, else the temporary folder)/simbench-agent-UID.
    #[arg(long, value_name = "DIR")]
    work_dir: Option<PathBuf>,
}

pub fn agent(args: &AgentArgs) -> i32 {
    match config_of(args) {
        Ok(config) => {
            hosting::signals::install();
            let ready = || {
                // A script (or a test) waits for this line.
                println!("listening on {}", config.listen);
                let _ = std::io::Write::flush(&mut std::io::stdout());
                eprintln!(
                    "agent: allowed kinds: {}; work folder {}",
                    config.allow.join(", "),
                    config.work_dir.display()
                );
            };
            match agent::serve(&config, &hosting::signals::interrupted, &ready) {
                Ok(()) => hosting::signals::received().map_or(0, |s| 128 + s),
                Err(e) => {
                    eprintln!("error: agent: {e}");
                    1
                }
            }
        }
        Err(message) => {
            eprintln!("error: agent: {message}");
            EXIT_CONFIG
        }
    }
}

fn config_of(args: &AgentArgs) -> Result<agent::AgentConfig, String> {
    let locator = scenario::Locator::parse(&args.listen)?;
    let files = [&args.certificate, &args.key, &args.ca];
    let tls = match locator.protocol {
        scenario::LocatorProtocol::Tls => {
            let [Some(certificate), Some(key), Some(ca)] = files else {
                return Err(format!(
                    "{} is a TLS locator: --certificate, --key and --ca are all needed (mutual authentication)",
                    args.listen
                ));
            };
            Some(net::LinkTls {
                certificate: certificate.clone(),
                key: key.clone(),
                ca: ca.clone(),
            })
        }
        scenario::LocatorProtocol::Tcp => {
            if !args.insecure {
                return Err(format!(
                    "{} is unauthenticated and unencrypted: anyone who reaches it could start the allowed kinds; use tls/ with --certificate, --key and --ca, or say --insecure",
                    args.listen
                ));
            }
            if files.iter().any(|f| f.is_some()) {
                return Err("--certificate, --key and --ca are for a tls/ locator".into());
            }
            None
        }
    };
    let allow: Vec<String> = args
        .allow
        .iter()
        .map(|k| k.trim().to_string())
        .filter(|k| !k.is_empty())
        .collect();
    if allow.is_empty() {
        return Err("--allow names no kind".into());
    }
    let known = scenario::kinds::names();
    if let Some(unknown) = allow.iter().find(|k| !known.contains(k)) {
        return Err(format!(
            "--allow: '{unknown}' is not a component kind (see `orchestrator describe`){}",
            scenario::suggest::did_you_mean(unknown, known.iter().map(|k| k.as_str()))
        ));
    }
    let executable = std::env::current_exe()
        .map_err(|e| format!("cannot find the orchestrator executable: {e}"))?;
    Ok(agent::AgentConfig {
        listen: args.listen.clone(),
        tls,
        allow,
        work_dir: args
            .work_dir
            .clone()
            .unwrap_or_else(agent::default_work_dir),
        executable,
        lease: hosting::remote::LINK_LEASE,
    })
}
