//! Two zenoh sessions on this machine's loopback: samples cross them intact, and a session
//! that cannot reach its peer fails within its bound, saying where it tried.

use std::time::{Duration, Instant};

use net::wire::{decode_output, encode_output};
use net::{Link, LinkConfig};
use transport::integrity::{output_crc, AliveCounter};
use transport::samples::{OutputHeader, Stage};

/// A loopback port free a moment ago.
fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("address").port()
}

fn sample(instant: u64, values: &[f64]) -> OutputHeader {
    let mut h = OutputHeader {
        instant,
        time: instant as f64 * 0.001,
        alive: instant + 1,
        compute_ns: 10,
        stage: Stage::Step as u32,
        count: values.len() as u32,
        crc: 0,
        reserved: 0,
    };
    h.crc = output_crc(&h, values);
    h
}

#[test]
fn samples_cross_a_tcp_link_intact_and_in_order() {
    let locator = format!("tcp/127.0.0.1:{}", free_port());
    let agent = Link::open(&LinkConfig {
        listen: vec![locator.clone()],
        ..LinkConfig::default()
    })
    .expect("agent listens");
    let run = Link::open(&LinkConfig {
        connect: vec![locator.clone()],
        connect_timeout: Duration::from_secs(10),
        ..LinkConfig::default()
    })
    .expect("run connects");
    assert_eq!(run.peers().len(), 1, "the run sees the agent");
    let receiver = agent.receiver("simbench/t/plant/out").expect("receiver");
    let sender = run.sender("simbench/t/plant/out").expect("sender");

    // The subscription reaches the sender's side asynchronously: repeat the first sample
    // until one arrives (bounded), then the rest must come in order, none lost.
    let values = [0.25, -1.5, f64::MAX];
    let mut bytes = Vec::new();
    encode_output(&sample(0, &values), &values, &mut bytes);
    let deadline = Instant::now() + Duration::from_secs(10);
    let first = loop {
        sender.send(&bytes).expect("send");
        if let Some(b) = receiver
            .recv_timeout(Duration::from_millis(50))
            .expect("receive")
        {
            break b;
        }
        assert!(Instant::now() < deadline, "no sample crossed within 10 s");
    };
    let mut back = Vec::new();
    let header = decode_output(&first, &mut back).expect("first sample checks");
    assert_eq!(header.instant, 0);
    assert_eq!(back, values);
    // Drain repeats of the first sample.
    while receiver
        .recv_timeout(Duration::from_millis(200))
        .expect("receive")
        .is_some()
    {}

    let mut alive = AliveCounter::default();
    alive.accept(1).expect("first");
    for k in 1..200u64 {
        let values = [k as f64, -(k as f64)];
        encode_output(&sample(k, &values), &values, &mut bytes);
        sender.send(&bytes).expect("send");
    }
    for k in 1..200u64 {
        let b = receiver
            .recv_timeout(Duration::from_secs(10))
            .expect("receive")
            .unwrap_or_else(|| panic!("sample {k} did not come within 10 s"));
        let header = decode_output(&b, &mut back).expect("sample checks");
        alive
            .accept(header.alive)
            .expect("none lost, none repeated");
        assert_eq!((header.instant, back[0]), (k, k as f64));
    }
    run.close().expect("close");
    agent.close().expect("close");
}

#[test]
fn a_peer_that_does_not_answer_fails_within_the_bound() {
    let locator = format!("tcp/127.0.0.1:{}", free_port());
    let started = Instant::now();
    let error = Link::open(&LinkConfig {
        connect: vec![locator.clone()],
        connect_timeout: Duration::from_millis(500),
        ..LinkConfig::default()
    })
    .err()
    .expect("nobody listens there");
    let elapsed = started.elapsed();
    let text = error.to_string();
    assert!(text.contains(&locator), "{text}");
    assert!(elapsed < Duration::from_secs(5), "took {elapsed:?}");
}

#[test]
fn a_missing_tls_file_is_named() {
    let error = Link::open(&LinkConfig {
        listen: vec![format!("tls/127.0.0.1:{}", free_port())],
        tls: Some(net::LinkTls {
            certificate: "/nonexistent/run.pem".into(),
            key: "/nonexistent/run.key".into(),
            ca: "/nonexistent/ca.pem".into(),
        }),
        ..LinkConfig::default()
    })
    .err()
    .expect("no such files");
    assert!(
        error.to_string().contains("/nonexistent/run.pem"),
        "{error}"
    );
}

#[test]
fn the_round_trip_floor_is_measured_over_the_link() {
    let locator = format!("tcp/127.0.0.1:{}", free_port());
    let agent = Link::open(&LinkConfig {
        listen: vec![locator.clone()],
        ..LinkConfig::default()
    })
    .expect("agent listens");
    let run = Link::open(&LinkConfig {
        connect: vec![locator],
        connect_timeout: Duration::from_secs(10),
        ..LinkConfig::default()
    })
    .expect("run connects");
    let echo = net::floor::Echo::start(&agent, "t").expect("echo");
    let mut times =
        net::floor::round_trips(&run, "t", 2000, Duration::from_secs(10)).expect("round trips");
    assert_eq!(times.len(), 2000);
    times.sort();
    let p50 = times[times.len() / 2];
    let p99 = times[times.len() * 99 / 100];
    eprintln!("zenoh round trip over loopback TCP: p50 {p50:?}, p99 {p99:?}");
    assert!(p50 <= p99 && p99 < Duration::from_secs(10));
    drop(echo);
    // Nobody echoes any more: a round trip fails within its bound, saying so.
    let started = Instant::now();
    let e = net::floor::round_trips(&run, "t", 1, Duration::from_millis(300)).unwrap_err();
    assert!(e.to_string().contains("no echo"), "{e}");
    assert!(started.elapsed() < Duration::from_secs(5));
}

#[test]
fn a_presence_is_seen_to_come_and_to_go_when_its_side_closes() {
    let locator = format!("tcp/127.0.0.1:{}", free_port());
    let agent = Link::open(&LinkConfig {
        listen: vec![locator.clone()],
        lease: Duration::from_secs(1),
        ..LinkConfig::default()
    })
    .expect("agent listens");
    let presence = agent.announce("simbench/t/agent").expect("announce");
    let run = Link::open(&LinkConfig {
        connect: vec![locator],
        connect_timeout: Duration::from_secs(10),
        lease: Duration::from_secs(1),
        ..LinkConfig::default()
    })
    .expect("run connects");
    let watch = run.watch("simbench/t/agent").expect("watch");
    assert_eq!(
        watch.next(Duration::from_secs(10)).expect("watch"),
        Some(net::Seen::Came)
    );
    drop(presence);
    assert_eq!(
        watch.next(Duration::from_secs(10)).expect("watch"),
        Some(net::Seen::Went),
        "a withdrawn presence goes"
    );
    let again = agent.announce("simbench/t/agent").expect("announce");
    assert_eq!(
        watch.next(Duration::from_secs(10)).expect("watch"),
        Some(net::Seen::Came)
    );
    let started = Instant::now();
    agent.close().expect("close");
    assert_eq!(
        watch.next(Duration::from_secs(10)).expect("watch"),
        Some(net::Seen::Went),
        "a closed side's presence goes"
    );
    assert!(started.elapsed() < Duration::from_secs(5));
    drop(again);
}
