//! Mutual TLS over a [`net::Link`] on loopback, with the certificates `agent --init` makes
//! ([`net::pki`]): a run holding a certificate of the agent's authority connects and its
//! samples flow; a peer with another authority's certificate, or with none, is refused;
//! a run refuses an agent whose certificate does not name the address it connects to,
//! and an agent's certificate does not pass for a run's.
//! And a `tcp/` link lets anyone in.

use std::path::Path;
use std::time::{Duration, Instant};

use net::pki::{self, AgentInit, Initialized};
use net::{Link, LinkConfig, LinkTls};

/// How long a refused open may take: its connect timeout plus a margin for a busy machine.
const OPEN_TIMEOUT: Duration = Duration::from_secs(2);
const OPEN_BOUND: Duration = Duration::from_secs(10);

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("address").port()
}

fn keys(dir: &Path, names: &[&str], port: u16) -> Initialized {
    pki::init(
        dir,
        &AgentInit {
            host: "agent1".into(),
            names: names.iter().map(|s| s.to_string()).collect(),
            port,
            valid_for: pki::DEFAULT_VALIDITY,
        },
    )
    .expect("init")
}

fn agent(locator: &str, tls: LinkTls) -> Link {
    Link::open(&LinkConfig {
        listen: vec![locator.to_string()],
        tls: Some(tls),
        ..LinkConfig::default()
    })
    .expect("agent listens")
}

fn run(locator: &str, tls: LinkTls) -> Result<Link, net::NetError> {
    Link::open(&LinkConfig {
        connect: vec![locator.to_string()],
        connect_timeout: OPEN_TIMEOUT,
        tls: Some(tls),
        ..LinkConfig::default()
    })
}

/// Sends `bytes` on `key` from `from` until `to` receives it, for at most `bound`; whether
/// one came.
fn crosses(from: &Link, to: &Link, key: &str, bound: Duration) -> bool {
    let receiver = to.receiver(key).expect("receiver");
    let sender = from.sender(key).expect("sender");
    let deadline = Instant::now() + bound;
    while Instant::now() < deadline {
        sender.send(b"sample").expect("send");
        if let Some(bytes) = receiver
            .recv_timeout(Duration::from_millis(50))
            .expect("receive")
        {
            assert_eq!(bytes, b"sample");
            return true;
        }
    }
    false
}

/// The open is refused within its bound, naming the locator.
fn assert_refused(result: Result<Link, net::NetError>, locator: &str, started: Instant) {
    let elapsed = started.elapsed();
    let error = match result {
        Ok(link) => panic!(
            "a peer that should be refused opened a session (peers {:?})",
            link.peers()
        ),
        Err(e) => e,
    };
    eprintln!("refused after {elapsed:?}: {error}");
    assert!(error.to_string().contains(locator), "{error}");
    assert!(elapsed < OPEN_BOUND, "refused only after {elapsed:?}");
}

#[test]
fn a_run_with_a_certificate_of_the_agents_authority_connects_and_samples_flow() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let keys = keys(tmp.path(), &["127.0.0.1", "localhost"], port);
    let locator = format!("tls/127.0.0.1:{port}");
    let agent = agent(&locator, keys.agent_tls());
    let run = run(&locator, keys.run_tls()).expect("the run is let in");
    assert_eq!(run.peers().len(), 1, "the run sees the agent");
    assert!(
        crosses(&run, &agent, "simbench/t/tick", Duration::from_secs(10)),
        "no sample from the run to the agent within 10 s"
    );
    assert!(
        crosses(&agent, &run, "simbench/t/out", Duration::from_secs(10)),
        "no sample from the agent to the run within 10 s"
    );
    run.close().unwrap();
    agent.close().unwrap();
}

#[test]
fn a_run_with_another_authoritys_certificate_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let mine = keys(&tmp.path().join("mine"), &["127.0.0.1"], port);
    let theirs = keys(&tmp.path().join("theirs"), &["127.0.0.1"], port);
    let locator = format!("tls/127.0.0.1:{port}");
    let agent = agent(&locator, mine.agent_tls());
    // The intruder trusts the agent (it has the agent's public ca.pem): only the agent's
    // check of the intruder's certificate stands in its way.
    let intruder = LinkTls {
        ca: mine.run_tls().ca,
        ..theirs.run_tls()
    };
    let started = Instant::now();
    assert_refused(run(&locator, intruder), &locator, started);
    assert!(agent.peers().is_empty(), "the agent has no peer");
    // And the genuine run still gets in afterwards.
    let genuine = run(&locator, mine.run_tls()).expect("the run is let in");
    assert_eq!(genuine.peers().len(), 1);
    genuine.close().unwrap();
    agent.close().unwrap();
}

#[test]
fn an_agent_with_another_authoritys_certificate_is_refused_by_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let mine = keys(&tmp.path().join("mine"), &["127.0.0.1"], port);
    let theirs = keys(&tmp.path().join("theirs"), &["127.0.0.1"], port);
    let locator = format!("tls/127.0.0.1:{port}");
    // An impostor listening where the run's agent should be, trusting the run's authority.
    let impostor = agent(
        &locator,
        LinkTls {
            ca: mine.agent_tls().ca,
            ..theirs.agent_tls()
        },
    );
    let started = Instant::now();
    assert_refused(run(&locator, mine.run_tls()), &locator, started);
    assert!(impostor.peers().is_empty());
    impostor.close().unwrap();
}

#[test]
fn a_peer_without_a_certificate_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let keys = keys(tmp.path(), &["127.0.0.1"], port);
    let locator = format!("tls/127.0.0.1:{port}");
    let agent = agent(&locator, keys.agent_tls());
    // A zenoh peer that trusts the agent's authority but shows no certificate of its own:
    // made with zenoh directly, since a Link with TLS always has one.
    let started = Instant::now();
    let opened = open_by_hand(&locator, &keys, false);
    let elapsed = started.elapsed();
    match &opened {
        Ok(_) => panic!("a peer without a certificate opened a session"),
        Err(e) => eprintln!("refused after {elapsed:?}: {e}"),
    }
    assert!(elapsed < OPEN_BOUND, "refused only after {elapsed:?}");
    assert!(agent.peers().is_empty(), "the agent has no peer");
    // The same hand-made peer showing the run's certificate gets in: it was refused for
    // the missing certificate, not for something else in its settings.
    let with = open_by_hand(&locator, &keys, true).expect("with the run's certificate");
    zenoh::Wait::wait(with.close()).unwrap();
    agent.close().unwrap();
}

/// A zenoh peer connecting to `locator`, trusting `keys`' authority, showing the run's
/// certificate only if `certificate`.
fn open_by_hand(
    locator: &str,
    keys: &Initialized,
    certificate: bool,
) -> zenoh::Result<zenoh::Session> {
    let mut config = zenoh::Config::default();
    let mut set = |key: &str, value: String| {
        config.insert_json5(key, &value).expect(key);
    };
    let quoted = |p: &Path| format!("\"{}\"", p.display());
    let tls = keys.run_tls();
    set("mode", "\"peer\"".into());
    set("listen/endpoints", "[]".into());
    set("connect/endpoints", format!("[\"{locator}\"]"));
    set("connect/timeout_ms", OPEN_TIMEOUT.as_millis().to_string());
    set("connect/exit_on_failure", "true".into());
    set("scouting/multicast/enabled", "false".into());
    set("transport/link/tls/root_ca_certificate", quoted(&tls.ca));
    if certificate {
        set(
            "transport/link/tls/connect_certificate",
            quoted(&tls.certificate),
        );
        set("transport/link/tls/connect_private_key", quoted(&tls.key));
        set("transport/link/tls/enable_mtls", "true".into());
    }
    zenoh::Wait::wait(zenoh::open(config))
}

#[test]
fn a_run_refuses_an_agent_whose_certificate_does_not_name_the_address() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    // Made for 192.0.2.7 and agent1.lab, but reached at 127.0.0.1.
    let keys = keys(tmp.path(), &["192.0.2.7", "agent1.lab"], port);
    let locator = format!("tls/127.0.0.1:{port}");
    let agent = agent(&locator, keys.agent_tls());
    let started = Instant::now();
    assert_refused(run(&locator, keys.run_tls()), &locator, started);
    assert!(agent.peers().is_empty());
    agent.close().unwrap();
}

#[test]
fn an_agents_certificate_does_not_pass_for_a_runs() {
    // Same authority, but the agent's certificate is a server's only: a key taken from
    // an agent's machine cannot start anything on another agent as a run.
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let keys = keys(tmp.path(), &["127.0.0.1"], port);
    let locator = format!("tls/127.0.0.1:{port}");
    let agent = agent(&locator, keys.agent_tls());
    let started = Instant::now();
    assert_refused(run(&locator, keys.agent_tls()), &locator, started);
    assert!(agent.peers().is_empty());
    agent.close().unwrap();
}

#[test]
fn a_tcp_link_lets_anyone_in() {
    // No authentication on tcp/: a peer with no keys at all connects and its samples are
    // delivered. What docs/REMOTE.md's "Security" says, shown.
    let locator = format!("tcp/127.0.0.1:{}", free_port());
    let agent = Link::open(&LinkConfig {
        listen: vec![locator.clone()],
        ..LinkConfig::default()
    })
    .expect("agent listens");
    let anyone = Link::open(&LinkConfig {
        connect: vec![locator],
        connect_timeout: OPEN_TIMEOUT,
        ..LinkConfig::default()
    })
    .expect("anyone connects");
    assert!(crosses(
        &anyone,
        &agent,
        "simbench/t/tick",
        Duration::from_secs(10)
    ));
    anyone.close().unwrap();
    agent.close().unwrap();
}

#[test]
fn the_printed_endpoint_is_one_a_scenario_reads() {
    // The endpoint --init prints for [hosts.NAME] is read by the scenario's own parser as
    // a tls/ locator at the first name and the port (IPv6 bracketed).
    let tmp = tempfile::tempdir().unwrap();
    for (dir, names, address) in [
        ("v4", vec!["192.0.2.7", "agent1.lab"], "192.0.2.7"),
        ("dns", vec!["agent1.lab"], "agent1.lab"),
        ("v6", vec!["2001:db8::7"], "[2001:db8::7]"),
    ] {
        let keys = keys(&tmp.path().join(dir), &names, 7447);
        let locator = scenario::Locator::parse(&keys.endpoint)
            .unwrap_or_else(|e| panic!("{}: {e}", keys.endpoint));
        assert_eq!(locator.protocol, scenario::LocatorProtocol::Tls);
        assert_eq!((locator.address.as_str(), locator.port), (address, 7447));
        assert!(keys
            .hosts_table()
            .contains(&format!("endpoint = \"{}\"", keys.endpoint)));
    }
}
