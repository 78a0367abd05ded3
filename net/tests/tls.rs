//! Mutual TLS over a [`net::Link`] on loopback, with the certificates `agent --init` makes
//! ([`net::pki`]): a run holding a certificate of the agent's authority connects and its
//! samples flow; a peer with another authority's certificate, or with none, is refused;
//! a run refuses an agent whose certificate does not name the address it connects to,
//! and an agent's certificate does not pass for a run's.
//! And a `tcp/` link lets anyone in.
//!
//! More run certificates from the kept authority (`agent --issue-run`,
//! [`net::pki::issue_run`]) are admitted by the agent as it runs, with its original files;
//! one from another authority, or past its validity, is refused.

use std::path::Path;
use std::time::{Duration, Instant};

use std::os::unix::fs::PermissionsExt;

use net::pki::{self, AgentInit, Initialized, IssueRun, Issued, Lifetime, PkiError};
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

fn issue(
    dir: &Path,
    name: &str,
    lifetime: Lifetime,
    out: Option<&Path>,
) -> Result<Issued, PkiError> {
    pki::issue_run(
        dir,
        &IssueRun {
            name: name.into(),
            lifetime,
            out: out.map(Path::to_path_buf),
        },
    )
}

/// The common name in the PEM certificate at `path`.
fn common_name(path: &Path) -> String {
    let bytes = std::fs::read(path).expect("certificate");
    let (_, pem) = x509_parser::pem::parse_x509_pem(&bytes).expect("PEM");
    let certificate = pem.parse_x509().expect("X.509");
    let name = certificate
        .subject()
        .iter_common_name()
        .next()
        .and_then(|cn| cn.as_str().ok())
        .expect("a common name")
        .to_string();
    name
}

#[test]
fn a_second_run_certificate_from_the_kept_authority_is_admitted_by_the_running_agent() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let keys = keys(&tmp.path().join("keys"), &["127.0.0.1"], port);
    let locator = format!("tls/127.0.0.1:{port}");
    // The agent runs with the files --init made, before the new certificate exists.
    let agent = agent(&locator, keys.agent_tls());
    let laptop = tmp.path().join("laptop");
    let issued = issue(&keys.dir, "laptop-anna", Lifetime::Default, Some(&laptop))
        .expect("issue a run certificate");
    let tls = issued.run_tls();
    assert_eq!(
        std::fs::read(&tls.ca).unwrap(),
        std::fs::read(keys.run_tls().ca).unwrap(),
        "the folder has the authority's certificate beside the run's"
    );
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&tls.key), 0o600);
    assert_eq!(mode(&laptop), 0o700);
    // Each names its holder: the agent (and whoever reads the file) can tell them apart.
    assert_eq!(
        common_name(&tls.certificate),
        "simbench run laptop-anna for agent agent1"
    );
    assert_ne!(
        common_name(&tls.certificate),
        common_name(&keys.run_tls().certificate)
    );
    // Valid until the authority's end at the latest (--init made it for a year).
    let authority = pki::validity_of(&keys.run_tls().ca).unwrap();
    assert!(issued.validity.not_after <= authority.not_after);
    assert_eq!(issued.authority_until, authority.not_after);

    let anna = run(&locator, tls).expect("the new run certificate is let in");
    assert_eq!(anna.peers().len(), 1);
    assert!(
        crosses(&anna, &agent, "simbench/t/tick", Duration::from_secs(10)),
        "no sample from the new run to the agent within 10 s"
    );
    anna.close().unwrap();
    // A second one, in the authority's own folder, and the first run's: all three in.
    let runner = issue(
        &keys.dir,
        "ci-runner-3",
        Lifetime::For(Duration::from_secs(2 * 24 * 3600)),
        None,
    )
    .expect("a second issue");
    assert_eq!(runner.dir, keys.dir);
    assert!(runner
        .hosts_table()
        .contains("certificate = \"run-ci-runner-3.pem\""));
    for tls in [runner.run_tls(), keys.run_tls()] {
        let link = run(&locator, tls).expect("let in");
        assert_eq!(link.peers().len(), 1);
        link.close().unwrap();
    }
    agent.close().unwrap();
}

#[test]
fn a_run_certificate_issued_by_another_authority_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let mine = keys(&tmp.path().join("mine"), &["127.0.0.1"], port);
    let theirs = keys(&tmp.path().join("theirs"), &["127.0.0.1"], port);
    let locator = format!("tls/127.0.0.1:{port}");
    let agent = agent(&locator, mine.agent_tls());
    // Issued after a fresh --init of another folder, trusting this agent's authority.
    let issued = issue(&theirs.dir, "intruder", Lifetime::Default, None).expect("issue");
    let intruder = LinkTls {
        ca: mine.run_tls().ca,
        ..issued.run_tls()
    };
    let started = Instant::now();
    assert_refused(run(&locator, intruder), &locator, started);
    assert!(agent.peers().is_empty(), "the agent has no peer");
    agent.close().unwrap();
}

#[test]
fn a_run_certificate_past_its_validity_is_refused_and_named_locally() {
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let keys = keys(tmp.path(), &["127.0.0.1"], port);
    let locator = format!("tls/127.0.0.1:{port}");
    let agent = agent(&locator, keys.agent_tls());
    let now = pki::now().unwrap();
    let day = time::Duration::days(1);
    let expired = issue(
        &keys.dir,
        "old",
        Lifetime::Between {
            not_before: now - day * 3,
            not_after: now - day,
        },
        None,
    )
    .expect("a certificate valid until yesterday");
    let started = Instant::now();
    assert_refused(run(&locator, expired.run_tls()), &locator, started);
    assert!(agent.peers().is_empty(), "the agent has no peer");
    // What the run can know before it connects: the date it expired on.
    let e = pki::check_current(
        &expired.run_tls().certificate,
        "the run's certificate",
        "ask for a new one",
        now,
    )
    .unwrap_err();
    let date = format!(
        "{:04}-{:02}-{:02}",
        (now - day).year(),
        (now - day).month() as u8,
        (now - day).day()
    );
    assert!(
        matches!(&e, PkiError::Expired { on, .. } if on.starts_with(&date)),
        "{e}"
    );
    assert!(e.to_string().contains("expired on"), "{e}");
    // One valid only from tomorrow is refused too, and said so.
    let later = issue(
        &keys.dir,
        "later",
        Lifetime::Between {
            not_before: now + day,
            not_after: now + day * 3,
        },
        None,
    )
    .expect("a certificate valid from tomorrow");
    let started = Instant::now();
    assert_refused(run(&locator, later.run_tls()), &locator, started);
    let e = pki::check_current(
        &later.run_tls().certificate,
        "the run's certificate",
        "",
        now,
    )
    .unwrap_err();
    assert!(matches!(e, PkiError::NotYetValid { .. }), "{e}");
    // The current one still gets in: the refusals were for the dates.
    let current = run(&locator, keys.run_tls()).expect("let in");
    assert!(pki::check_current(
        &keys.run_tls().certificate,
        "the run's certificate",
        "",
        now
    )
    .is_ok());
    current.close().unwrap();
    agent.close().unwrap();
}

#[test]
fn issuing_never_replaces_a_file_and_writes_nothing_then() {
    let tmp = tempfile::tempdir().unwrap();
    let keys = keys(&tmp.path().join("keys"), &["127.0.0.1"], 7447);
    let first = issue(&keys.dir, "anna", Lifetime::Default, None).expect("issue");
    let before = std::fs::read(first.run_tls().key).unwrap();
    let e = issue(&keys.dir, "anna", Lifetime::Default, None).unwrap_err();
    assert!(
        matches!(&e, PkiError::Exists { path } if path.ends_with("run-anna.pem")),
        "{e}"
    );
    assert!(e.to_string().contains("nothing was written"), "{e}");
    assert_eq!(std::fs::read(first.run_tls().key).unwrap(), before);
    // Only the key there: refused too, the certificate not written.
    std::fs::remove_file(first.run_tls().certificate).unwrap();
    assert!(matches!(
        issue(&keys.dir, "anna", Lifetime::Default, None),
        Err(PkiError::Exists { path }) if path.ends_with("run-anna.key")
    ));
    assert!(!first.run_tls().certificate.exists());
    // Another folder holding another authority's ca.pem: refused, nothing written there.
    let out = tmp.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("ca.pem"), "someone else's").unwrap();
    let e = issue(&keys.dir, "bob", Lifetime::Default, Some(&out)).unwrap_err();
    assert!(
        matches!(&e, PkiError::Exists { path } if path.ends_with("ca.pem")),
        "{e}"
    );
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
    assert_eq!(
        std::fs::read_to_string(out.join("ca.pem")).unwrap(),
        "someone else's"
    );
    // The same ca.pem there already is kept, not written again.
    std::fs::copy(keys.run_tls().ca, out.join("ca.pem")).unwrap();
    let bob = issue(&keys.dir, "bob", Lifetime::Default, Some(&out))
        .expect("issue beside the same ca.pem");
    assert_eq!(bob.files.len(), 2, "{:?}", bob.files);
}

#[test]
fn issuing_needs_the_authoritys_own_files_and_stays_within_its_validity() {
    let tmp = tempfile::tempdir().unwrap();
    let mine = keys(&tmp.path().join("mine"), &["127.0.0.1"], 7447);
    let theirs = keys(&tmp.path().join("theirs"), &["127.0.0.1"], 7447);
    let listing = |dir: &Path| {
        let mut names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        names
    };
    // A folder whose ca.key is another authority's: the new certificate would not
    // verify against its ca.pem, so nothing is written.
    let mixed = tmp.path().join("mixed");
    std::fs::create_dir(&mixed).unwrap();
    for (file, from) in [
        ("ca.pem", &mine.dir),
        ("agent.json", &mine.dir),
        ("ca.key", &theirs.dir),
    ] {
        std::fs::copy(from.join(file), mixed.join(file)).unwrap();
    }
    let e = issue(&mixed, "anna", Lifetime::Default, None).unwrap_err();
    assert!(matches!(e, PkiError::NotThisAuthority { .. }), "{e}");
    assert_eq!(listing(&mixed).len(), 3);
    // The authority's name comes from agent.json: another host's does not verify either.
    let record = std::fs::read_to_string(mine.dir.join("agent.json")).unwrap();
    std::fs::copy(mine.dir.join("ca.key"), mixed.join("ca.key")).unwrap();
    std::fs::write(mixed.join("agent.json"), record.replace("agent1", "agent2")).unwrap();
    let e = issue(&mixed, "anna", Lifetime::Default, None).unwrap_err();
    assert!(matches!(e, PkiError::NotThisAuthority { .. }), "{e}");
    assert_eq!(listing(&mixed).len(), 3);
    // ca.key moved offline: said so.
    std::fs::remove_file(mixed.join("ca.key")).unwrap();
    let e = issue(&mixed, "anna", Lifetime::Default, None).unwrap_err();
    assert!(
        matches!(&e, PkiError::Missing { path, .. } if path.ends_with("ca.key")),
        "{e}"
    );
    assert!(e.to_string().contains("offline"), "{e}");
    // Never after the authority's end; by default until then when that is sooner.
    let short = tmp.path().join("short");
    let init = pki::init(
        &short,
        &AgentInit {
            host: "agent1".into(),
            names: vec!["127.0.0.1".into()],
            port: 7447,
            valid_for: Duration::from_secs(10 * 24 * 3600),
        },
    )
    .unwrap();
    let e = issue(
        &short,
        "anna",
        Lifetime::For(Duration::from_secs(30 * 24 * 3600)),
        None,
    )
    .unwrap_err();
    assert!(matches!(e, PkiError::OutlivesAuthority { .. }), "{e}");
    let capped = issue(&short, "anna", Lifetime::Default, None).expect("until the authority's end");
    assert_eq!(
        capped.validity.not_after,
        init.not_after.replace_nanosecond(0).unwrap()
    );
    // Names that cannot be in file names are refused.
    for bad in ["", "../x", "a b", "-x"] {
        assert!(
            matches!(
                issue(&short, bad, Lifetime::Default, None),
                Err(PkiError::BadRunName(_))
            ),
            "{bad:?}"
        );
    }
}
