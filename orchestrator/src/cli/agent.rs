//! `orchestrator agent`: serves runs of other machines (see `docs/REMOTE.md`).

use std::path::PathBuf;

use super::common::EXIT_CONFIG;

#[derive(Debug, Clone, clap::Args)]
pub struct AgentArgs {
    /// The one zenoh locator to listen on: tls/ADDRESS:PORT (mutual TLS, needs
    /// --certificate, --key and --ca), or tcp/ADDRESS:PORT with --insecure. Nothing else
    /// is bound: no multicast scouting, no other interface.
    #[arg(
        long,
        value_name = "LOCATOR",
        required_unless_present_any = ["init", "issue_run"]
    )]
    listen: Option<String>,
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
    /// `fmu` runs the FMUs runs send: native code of the run's choosing, as this user
    /// (so it is taken only with tls/, where only authenticated runs can send one).
    #[arg(
        long,
        value_name = "KIND[,KIND…]",
        value_delimiter = ',',
        required_unless_present_any = ["init", "issue_run", "allow_command"]
    )]
    allow: Vec<String>,
    /// An external program this agent runs (and describes), repeatable: the whole command
    /// line as a shell splits it, its program found on PATH, its arguments exactly;
    /// `--describe` or `--launch FILE` comes after. Any other command is refused.
    #[arg(long, value_name = "COMMAND")]
    allow_command: Vec<String>,
    /// Where each run gets its private folder (0700); default: the user's runtime folder
    /// ($XDG_RUNTIME_DIR, else the temporary folder)/simbench-agent-UID.
    #[arg(long, value_name = "DIR")]
    work_dir: Option<PathBuf>,
    /// Instead of serving: make in DIR a certificate authority, this agent's certificate
    /// and a run's (never replacing a file), print which file goes where, and exit.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with_all = ["listen", "certificate", "key", "ca", "insecure", "allow", "allow_command", "work_dir"]
    )]
    init: Option<PathBuf>,
    /// With --init: the agent's name in scenarios (`[hosts.NAME]`).
    #[arg(long, value_name = "NAME", requires = "init", default_value = "agent")]
    host: String,
    /// With --init: the IP addresses and DNS names the agent is reached at (its
    /// certificate names them; the first is the endpoint's).
    #[arg(
        long,
        value_name = "ADDRESS[,NAME…]",
        value_delimiter = ',',
        requires = "init"
    )]
    names: Vec<String>,
    /// With --init: the port the agent will listen on.
    #[arg(long, requires = "init", default_value_t = 7447)]
    port: u16,
    /// With --init: how many days the certificates are valid (default 365). With
    /// --issue-run: the new certificate's (default 365, or until the authority's end if
    /// sooner; never after it).
    #[arg(long, value_name = "N")]
    days: Option<u64>,
    /// Instead of serving: sign one more run certificate with the authority --init left
    /// in DIR (its ca.key, ca.pem and agent.json), for another operator or CI runner;
    /// the agent admits it without a restart. Never replaces a file; prints which file
    /// goes where and the [hosts.NAME] table.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with_all = ["init", "listen", "certificate", "key", "ca", "insecure", "allow", "work_dir"]
    )]
    issue_run: Option<PathBuf>,
    /// With --issue-run: who holds the certificate (its name says so, and its files are
    /// run-WHO.pem and run-WHO.key), e.g. laptop-anna or ci-runner-3.
    #[arg(long, value_name = "WHO", requires = "issue_run")]
    name: Option<String>,
    /// With --issue-run: the folder to write to (made if missing, with a copy of ca.pem,
    /// so that it is all the run's machine needs); default DIR.
    #[arg(long, value_name = "DIR2", requires = "issue_run")]
    out: Option<PathBuf>,
}

pub fn agent(args: &AgentArgs) -> i32 {
    if let Some(dir) = &args.init {
        return init(dir, args);
    }
    if let Some(dir) = &args.issue_run {
        return issue_run(dir, args);
    }
    if args.days.is_some() {
        eprintln!("error: agent: --days is for --init or --issue-run");
        return EXIT_CONFIG;
    }
    match config_of(args) {
        Ok(config) => {
            hosting::signals::install();
            let ready = || {
                // A script (or a test) waits for this line.
                println!("listening on {}", config.listen);
                let _ = std::io::Write::flush(&mut std::io::stdout());
                eprintln!(
                    "agent: allowed kinds: {}; allowed commands: {}; work folder {}",
                    config.allow.join(", "),
                    agent::allow::listed(&config.allow_commands),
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

/// `agent --init DIR`: the keys of mutual TLS, and what to do with them.
fn init(dir: &std::path::Path, args: &AgentArgs) -> i32 {
    if args.names.is_empty() {
        eprintln!("error: agent --init: --names is missing: the addresses (and DNS names) the agent is reached at, e.g. --names 192.0.2.7,agent1.lab");
        return EXIT_CONFIG;
    }
    let request = net::pki::AgentInit {
        host: args.host.clone(),
        names: args.names.clone(),
        port: args.port,
        valid_for: args.days.map_or(net::pki::DEFAULT_VALIDITY, days),
    };
    match net::pki::init(dir, &request) {
        Ok(made) => {
            print!("{made}");
            0
        }
        Err(e) => {
            eprintln!("error: agent --init: {e}");
            EXIT_CONFIG
        }
    }
}

/// `agent --issue-run DIR --name WHO`: one more run certificate from DIR's authority.
fn issue_run(dir: &std::path::Path, args: &AgentArgs) -> i32 {
    let Some(name) = &args.name else {
        eprintln!("error: agent --issue-run: --name is missing: who holds the certificate, e.g. --name laptop-anna");
        return EXIT_CONFIG;
    };
    let request = net::pki::IssueRun {
        name: name.clone(),
        lifetime: args.days.map_or(net::pki::Lifetime::Default, |d| {
            net::pki::Lifetime::For(days(d))
        }),
        out: args.out.clone(),
    };
    match net::pki::issue_run(dir, &request) {
        Ok(issued) => {
            print!("{issued}");
            0
        }
        Err(e) => {
            eprintln!("error: agent --issue-run: {e}");
            EXIT_CONFIG
        }
    }
}

fn days(n: u64) -> std::time::Duration {
    std::time::Duration::from_secs(n.saturating_mul(24 * 3600))
}

/// What to do about the agent's own certificate or authority past its dates.
const RENEW_AGENT_KEYS: &str = "make new keys with `orchestrator agent --init NEWDIR` and give the runs its new ca.pem and run certificates";

/// The agent's certificate and its authority are valid now: an agent past its dates
/// would be refused by every run's handshake, which the run sees only as silence.
fn check_dates(certificate: &std::path::Path, ca: &std::path::Path) -> Result<(), String> {
    let now = net::pki::now().map_err(|e| e.to_string())?;
    for (path, what) in [
        (certificate, "the agent's certificate (--certificate)"),
        (ca, "the agent's authority (--ca)"),
    ] {
        net::pki::check_current(path, what, RENEW_AGENT_KEYS, now).map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn config_of(args: &AgentArgs) -> Result<agent::AgentConfig, String> {
    // clap requires --listen without --init.
    let listen = args.listen.as_deref().unwrap_or_default();
    let locator = scenario::Locator::parse(listen).map_err(|e| e.to_string())?;
    let files = [&args.certificate, &args.key, &args.ca];
    let tls = match locator.protocol {
        scenario::LocatorProtocol::Tls => {
            let [Some(certificate), Some(key), Some(ca)] = files else {
                return Err(format!(
                    "{} is a TLS locator: --certificate, --key and --ca are all needed (mutual authentication)",
                    listen
                ));
            };
            check_dates(certificate, ca)?;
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
                    listen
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
    let allow_commands = args
        .allow_command
        .iter()
        .map(|c| {
            agent::allow::AllowedCommand::parse(c)
                .map_err(|e| format!("--allow-command {c:?}: {e}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if allow.is_empty() && allow_commands.is_empty() {
        return Err("--allow names no kind (and no --allow-command is given)".into());
    }
    if allow.iter().any(|k| k == kind_external::EXTERNAL_KIND) {
        return Err(format!(
            "--allow: '{}' programs are allowed each by its command line: --allow-command 'python3 /opt/ctl.py'",
            kind_external::EXTERNAL_KIND
        ));
    }
    if tls.is_none() && allow.iter().any(|k| k == kind_fmu::FMU_KIND) {
        return Err(format!(
            "--allow {}: an FMU is native code the run sends, run as this user; it is taken only from authenticated runs: listen on tls/ with --certificate, --key and --ca",
            kind_fmu::FMU_KIND
        ));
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
        listen: listen.to_string(),
        tls,
        allow,
        allow_commands,
        work_dir: args
            .work_dir
            .clone()
            .unwrap_or_else(agent::default_work_dir),
        executable,
        lease: hosting::remote::LINK_LEASE,
    })
}
