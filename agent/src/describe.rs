//! An external program described where it runs: a run's scenario is loaded with the
//! description its program prints on this machine (`COMMAND --describe`), so that the
//! run checks and shows exactly what a local run would, and its handshake's fingerprint
//! is of the bytes this program prints here.

use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::Scope;

use net::remote::{Describe, DescribeReply, Refusal};
use net::{Request, Requests};

use crate::{allow, AgentConfig};

/// Answers description requests, each on a thread of its own, until `stop` says so.
pub(crate) fn serve<'scope, 'env>(
    config: &'env AgentConfig,
    describes: &'env Requests,
    stop: &'env (dyn Fn() -> bool + Sync),
    scope: &'scope Scope<'scope, 'env>,
) {
    while !stop() {
        match describes.next(crate::POLL) {
            Ok(Some(request)) => {
                scope.spawn(move || answer(config, request));
            }
            Ok(None) => {}
            Err(e) => {
                eprintln!("agent: {e}");
                return;
            }
        }
    }
}

fn answer(config: &AgentConfig, request: Request) {
    let reply = reply(config, &request.payload());
    if let Err(e) = request.answer(&reply.encode()) {
        eprintln!("agent: cannot answer a description request: {e}");
    }
}

/// What is said to a description request: the program's description, or why not.
fn reply(config: &AgentConfig, payload: &[u8]) -> DescribeReply {
    let describe = match Describe::decode(payload) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("agent: refused a malformed description request: {e}");
            return DescribeReply::Refused {
                reason: Refusal::Malformed,
                detail: e.to_string(),
            };
        }
    };
    let Some(allowed) = allow::find(&config.allow_commands, &describe.command) else {
        let detail = not_allowed(config, &describe.command);
        eprintln!(
            "agent: refused to describe '{}' of host '{}': {detail}",
            describe.component, describe.host
        );
        return DescribeReply::Refused {
            reason: Refusal::NotAllowed,
            detail,
        };
    };
    // Described in a private folder of its own, as it runs in its run's.
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let folder = config.work_dir.join(format!(
        "describe-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    if let Err(e) = crate::make_private_dir(&folder) {
        return DescribeReply::Refused {
            reason: Refusal::Transport,
            detail: e.to_string(),
        };
    }
    let described = kind_external::describe::run_in(&allowed.argv(), &folder);
    if let Err(e) = std::fs::remove_dir_all(&folder) {
        eprintln!("agent: cannot remove {}: {e}", folder.display());
    }
    match described {
        Ok(printed) => {
            eprintln!(
                "agent: described '{}' of host '{}' ({} bytes)",
                describe.component,
                describe.host,
                printed.len()
            );
            DescribeReply::Described(printed)
        }
        Err(e) => DescribeReply::Refused {
            reason: Refusal::Failed,
            detail: e.to_string(),
        },
    }
}

/// Why `command` is refused, in the style of a kind's refusal.
pub(crate) fn not_allowed(config: &AgentConfig, command: &[String]) -> String {
    format!(
        "command `{}` is not allowed there (allowed commands: {})",
        kind_external::shown_command(command),
        allow::listed(&config.allow_commands)
    )
}
