//! What `orchestrator agent --init` does, until the flag is wired:
//! `agent_init DIR HOST PORT NAME...` makes the authority, the agent's and a run's keys
//! in DIR for an agent called HOST in scenarios, listening on PORT and reached at the
//! NAMEs (IP addresses or DNS names), and prints what to copy where.

use std::path::Path;

use net::pki::{self, AgentInit};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, host, port, names @ ..] = &args[..] else {
        eprintln!("usage: agent_init DIR HOST PORT NAME... (e.g. agent_init keys agent1 7447 192.0.2.7 agent1.lab)");
        std::process::exit(2);
    };
    let Ok(port) = port.parse::<u16>() else {
        eprintln!("error: '{port}' is not a port");
        std::process::exit(2);
    };
    let request = AgentInit {
        host: host.clone(),
        names: names.to_vec(),
        port,
        valid_for: pki::DEFAULT_VALIDITY,
    };
    match pki::init(Path::new(dir), &request) {
        Ok(done) => print!("{done}"),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
