//! zenoh's round-trip floor between two machines (or network namespaces):
//!
//! * `floor echo LOCATOR`: listens on LOCATOR and echoes until its standard input closes;
//! * `floor ping LOCATOR COUNT`: connects, makes COUNT round trips, prints
//!   `p50_us=… p99_us=…` and exits 0;
//! * `floor watch LOCATOR`: connects, prints `came` when the echo's presence is seen and
//!   `went ms=…` (since `came`) when it goes, then exits 0.
//!
//! Both sides keep a link lease of [`LEASE`], so a lost link is noticed within it.
//!
//! Plain TCP only: it measures the link, not the authentication.

use std::io::Read;
use std::time::Duration;

use net::{Link, LinkConfig};

const TIMEOUT: Duration = Duration::from_secs(10);
const LEASE: Duration = Duration::from_secs(1);
const PRESENCE: &str = "simbench/floor/echo";

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        ["echo", locator] => echo(locator),
        ["ping", locator, count] => match count.parse() {
            Ok(n) => ping(locator, n),
            Err(_) => Err(format!("'{count}' is not a count")),
        },
        ["watch", locator] => watch(locator),
        _ => {
            Err("usage: floor echo LOCATOR | floor ping LOCATOR COUNT | floor watch LOCATOR".into())
        }
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn echo(locator: &str) -> Result<(), String> {
    let link = Link::open(&LinkConfig {
        listen: vec![locator.to_string()],
        lease: LEASE,
        ..LinkConfig::default()
    })
    .map_err(|e| e.to_string())?;
    let _presence = link.announce(PRESENCE).map_err(|e| e.to_string())?;
    let _echo = net::floor::Echo::start(&link, "floor").map_err(|e| e.to_string())?;
    println!("listening");
    // Until the parent closes our standard input (or dies).
    let mut sink = Vec::new();
    let _ = std::io::stdin().read_to_end(&mut sink);
    Ok(())
}

fn ping(locator: &str, count: usize) -> Result<(), String> {
    let link = Link::open(&LinkConfig {
        connect: vec![locator.to_string()],
        connect_timeout: TIMEOUT,
        lease: LEASE,
        ..LinkConfig::default()
    })
    .map_err(|e| e.to_string())?;
    let mut times =
        net::floor::round_trips(&link, "floor", count, TIMEOUT).map_err(|e| e.to_string())?;
    if times.is_empty() {
        return Err("no round trip made (count 0)".into());
    }
    times.sort();
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    println!(
        "p50_us={:.1} p99_us={:.1}",
        us(times[times.len() / 2]),
        us(times[times.len() * 99 / 100])
    );
    let _ = link.close();
    Ok(())
}

fn watch(locator: &str) -> Result<(), String> {
    let link = Link::open(&LinkConfig {
        connect: vec![locator.to_string()],
        connect_timeout: TIMEOUT,
        lease: LEASE,
        ..LinkConfig::default()
    })
    .map_err(|e| e.to_string())?;
    let watch = link.watch(PRESENCE).map_err(|e| e.to_string())?;
    let next = |what: &str, want: net::Seen| -> Result<(), String> {
        match watch
            .next(Duration::from_secs(30))
            .map_err(|e| e.to_string())?
        {
            Some(seen) if seen == want => Ok(()),
            Some(other) => Err(format!("saw {other:?} while waiting for {what}")),
            None => Err(format!("no {what} within 30 s")),
        }
    };
    next("the echo's presence", net::Seen::Came)?;
    println!("came");
    let came = std::time::Instant::now();
    next("the echo to go", net::Seen::Went)?;
    println!("went ms={}", came.elapsed().as_millis());
    Ok(())
}
