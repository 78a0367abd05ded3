//! Components on other hosts: each run there by an `orchestrator agent`, stepped by the
//! master in its place of the step's sequence (as a component hosted in the orchestrator
//! is, see [`crate::local`]): the master gathers its inputs, sends them with the tick
//! over zenoh, waits (bounded by the step timeout) for its output sample, checks its CRC
//! and alive counter, and publishes it for the local readers. Overrides of its ports are
//! applied here: inputs before they are sent, outputs once received.
//!
//! Every fault names the host and its endpoint: an agent that does not answer at the
//! start, refuses, loses the link, or whose component dies or hangs there.

use std::time::{Duration, Instant};

use net::remote::{self, ComponentStart, FromAgent, Open, OpenReply, Refusal, SentFile, ToAgent};
use net::{Link, LinkConfig, LinkTls, Presence, Receiver, Seen, Sender, Watch};
use transport::integrity::{self, AliveCounter};
use transport::samples::{Clock, Op, OutputHeader, Stage};
use transport::wiring::Wiring;

use crate::latency::LatencyRecorder;
use crate::local::Inputs;
use crate::{Fault, FaultKind};
use scenario::Scenario;

/// How long a silent link or agent is kept before it counts as gone: short, so that a
/// cut link is named well within the step timeout, and 4 keep-alives per lease.
pub const LINK_LEASE: Duration = Duration::from_secs(1);
/// Beyond the step timeout, how long the master waits for the agent's own report of a
/// late component (it says more than a silence does).
const REPORT_SLACK: Duration = Duration::from_millis(500);
/// How often a wait looks at the agent's presence.
const PRESENCE_POLL: Duration = Duration::from_millis(50);
/// Round trips of zenoh's floor measured over each host's link at the start, and again
/// after the last step (the machine's load then counts as much as at the start).
const FLOOR_ROUND_TRIPS: usize = 200;
/// How long a component on another host gets to say it terminated.
const TERMINATE_WAIT: Duration = Duration::from_secs(3);

/// What to do about a run certificate past its validity.
pub const RENEW_RUN_CERTIFICATE: &str = "ask whoever keeps the agent's authority for a new one (orchestrator agent --issue-run DIR --name WHO)";

/// The run's own certificate for `spec` checked against this machine's clock (`None` for
/// a tcp/ host, which has none): over TLS the agent's refusal of an expired certificate
/// reaches the run only as a connect timeout, so what can be known here is said here.
pub fn check_run_certificate(
    spec: &scenario::HostSpec,
) -> Result<Option<net::pki::Validity>, net::PkiError> {
    let Some(tls) = &spec.tls else {
        return Ok(None);
    };
    let now = net::pki::now()?;
    net::pki::check_current(
        &tls.certificate,
        "the run's certificate",
        RENEW_RUN_CERTIFICATE,
        now,
    )
    .map(Some)
}

/// One host of the run: its link and what is known of its agent.
struct Host {
    name: String,
    endpoint: String,
    link: Link,
    _presence: Presence,
    watch: Watch,
    /// Why the agent is gone, once it is.
    lost: Option<String>,
    /// Per hand-off: its round trip minus the component's compute time [ns].
    network: LatencyRecorder,
    /// zenoh's own round trips over the link, measured at the start and at the end.
    floor: LatencyRecorder,
    /// The name its floor is measured under, and the payloads' sizes (a tick's, an
    /// answer's).
    floor_name: String,
    floor_sizes: net::floor::Sizes,
}

/// One component on another host.
struct Component {
    /// Its index among the scenario's components.
    index: usize,
    name: String,
    host: usize,
    inputs: Inputs,
    to: Sender,
    from: Receiver,
    clock_alive: u64,
    inputs_alive: u64,
    outputs_alive: AliveCounter,
    /// When its last tick was sent.
    sent: Instant,
    terminated: bool,
    bytes: Vec<u8>,
}

/// The components of a run on other hosts, and their links.
pub struct Remotes {
    hosts: Vec<Host>,
    components: Vec<Component>,
    step_timeout: Duration,
}

/// What a component on another host sent for a tick.
pub struct Answer {
    pub stage: Stage,
    pub instant: u64,
    pub time: f64,
    pub compute_ns: u64,
    /// Why it asks to end the simulation, if it does.
    pub ended: Option<String>,
}

/// The network part of the hand-offs to one host, for the summary (and its samples, for
/// a caller that merges several runs': the bench).
#[derive(Debug, Clone)]
pub struct NetworkFigures {
    pub host: String,
    pub endpoint: String,
    pub hand_offs: u64,
    /// Round trip minus the remote component's compute time [µs].
    pub p50_us: f64,
    pub p99_us: f64,
    /// zenoh's own round trip over the same link, measured at the start and the end [µs].
    pub floor_p50_us: f64,
    pub floor_p99_us: f64,
    pub floor_round_trips: u64,
    /// Each hand-off's network part.
    pub hand_off_times: LatencyRecorder,
    /// Each of zenoh's round trips.
    pub floor_times: LatencyRecorder,
}

impl NetworkFigures {
    /// The hand-off's median over the floor's.
    pub fn ratio(&self) -> f64 {
        if self.floor_p50_us > 0.0 {
            self.p50_us / self.floor_p50_us
        } else {
            0.0
        }
    }
}

fn fault(name: &str, kind: FaultKind, host: &Host, detail: impl std::fmt::Display) -> Fault {
    Fault {
        component: name.to_string(),
        kind,
        detail: format!("on host '{}' ({}): {detail}", host.name, host.endpoint),
    }
}

fn kind_of(reason: Refusal) -> FaultKind {
    match reason {
        Refusal::Died => FaultKind::Died,
        Refusal::TimedOut => FaultKind::TimedOut,
        Refusal::Failed => FaultKind::Failed,
        Refusal::NotAllowed | Refusal::Malformed | Refusal::Transport | Refusal::File => {
            FaultKind::Transport
        }
    }
}

/// How a run links to host `spec`'s agent: it connects only, within `connect_timeout`.
pub fn link_config(spec: &scenario::HostSpec, connect_timeout: Duration) -> LinkConfig {
    LinkConfig {
        listen: Vec::new(),
        connect: vec![spec.endpoint.to_string()],
        connect_timeout,
        tls: spec.tls.as_ref().map(|t| LinkTls {
            certificate: t.certificate.clone(),
            key: t.key.clone(),
            ca: t.ca.clone(),
        }),
        lease: LINK_LEASE,
    }
}

/// How long the handshake before zenoh's connect may take at most (it takes a few
/// milliseconds; zenoh's connect, bounded by the start-up timeout, follows in any case).
const HANDSHAKE_WAIT: Duration = Duration::from_secs(2);

/// One TLS handshake with the agent as zenoh's will be: `Err` with what each side
/// refused, which zenoh would only report as a connect timeout.
fn refused_handshake(
    spec: &scenario::HostSpec,
    tls: &LinkTls,
    timeout: Duration,
) -> Result<(), String> {
    let address = format!("{}:{}", spec.endpoint.address, spec.endpoint.port);
    match net::probe::handshake(&address, tls, timeout.min(HANDSHAKE_WAIT)) {
        Ok(net::probe::Handshake::RefusedByAgent(alert)) => Err(format!(
            "its agent refused this run's certificate ({alert}): it is not signed by the agent's authority, or is past its dates there; ask whoever keeps the agent's authority for one (orchestrator agent --issue-run DIR --name WHO)"
        )),
        Ok(net::probe::Handshake::AgentNotTrusted(why)) => Err(format!(
            "this run does not trust the agent's certificate ({why}): it is not signed by the authority in ca, or not made for {}",
            spec.endpoint.address
        )),
        Ok(net::probe::Handshake::Accepted | net::probe::Handshake::Inconclusive(_)) => Ok(()),
        Err(e) => Err(e.to_string()),
    }
}

/// A fresh id for the run's keys.
fn run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    format!("{}-{:x}", std::process::id(), nanos & 0xffff_ffff_ffff)
}

impl Remotes {
    /// Connects to every host the scenario's components use and has its agent start
    /// them; waits for all, within the start-up timeout.
    pub fn start(
        scenario: &Scenario,
        wiring: &Wiring,
        idle_timeout: Duration,
    ) -> Result<Remotes, Vec<Fault>> {
        let run = run_id();
        let mut remotes = Remotes {
            hosts: Vec::new(),
            components: Vec::new(),
            step_timeout: scenario.run.step_timeout,
        };
        let timeout = scenario.run.startup_timeout;
        for spec in &scenario.hosts {
            let on_host: Vec<usize> = (0..scenario.components.len())
                .filter(|&c| scenario.host_of(c).is_some_and(|h| h.name == spec.name))
                .collect();
            if on_host.is_empty() {
                continue;
            }
            let names = |detail: String, kind: FaultKind| -> Vec<Fault> {
                on_host
                    .iter()
                    .map(|&c| Fault {
                        component: scenario.components[c].name.clone(),
                        kind,
                        detail: format!("on host '{}' ({}): {detail}", spec.name, spec.endpoint),
                    })
                    .collect()
            };
            check_run_certificate(spec).map_err(|e| names(e.to_string(), FaultKind::Transport))?;
            let config = link_config(spec, timeout);
            if let Some(tls) = &config.tls {
                refused_handshake(spec, tls, timeout)
                    .map_err(|why| names(why, FaultKind::Transport))?;
            }
            // zenoh does not tell a refused handshake from silence: say what it may be.
            let tls_hint = if config.tls.is_some() {
                " (over tls/ this is also what the agent refusing this run's certificate, or a certificate of the agent not made for this address, looks like)"
            } else {
                ""
            };
            let link = Link::open(&config).map_err(|e| {
                names(
                    format!(
                        "its agent did not answer within the start-up timeout of {} s{tls_hint}: {e}",
                        timeout.as_secs_f64()
                    ),
                    FaultKind::TimedOut,
                )
            })?;
            let announced = link
                .announce(&remote::orchestrator_presence(&run))
                .and_then(|p| link.watch(&remote::agent_presence(&run)).map(|w| (p, w)));
            let (presence, watch) =
                announced.map_err(|e| names(e.to_string(), FaultKind::Transport))?;
            let host = remotes.hosts.len();
            remotes.hosts.push(Host {
                name: spec.name.clone(),
                endpoint: spec.endpoint.to_string(),
                link,
                _presence: presence,
                watch,
                lost: None,
                network: LatencyRecorder::new(),
                floor: LatencyRecorder::new(),
                floor_name: remote::floor_name(&run),
                floor_sizes: net::floor::Sizes::SMALLEST,
            });
            let mut starts = Vec::new();
            let mut sent = 0;
            let mut sizes = net::floor::Sizes::SMALLEST;
            for &c in &on_host {
                let hand_off = hand_off_sizes(&wiring.components[c]);
                sizes.ping = sizes.ping.max(hand_off.ping);
                sizes.pong = sizes.pong.max(hand_off.pong);
                let name = &scenario.components[c].name;
                let unstartable = |why: Unstartable| {
                    vec![Fault {
                        component: name.clone(),
                        kind: FaultKind::Transport,
                        detail: format!("on host '{}' ({}): {why}", spec.name, spec.endpoint),
                    }]
                };
                let start =
                    component_start(scenario, wiring, c, idle_timeout).map_err(unstartable)?;
                sent += start.file.as_ref().map_or(0, |f| f.size);
                starts.push(start);
                let link = &remotes.hosts[host].link;
                let ports = link
                    .sender(&remote::to_component(&run, name))
                    .and_then(|s| {
                        link.receiver(&remote::from_component(&run, name))
                            .map(|r| (s, r))
                    });
                let (to, from) = ports.map_err(|e| names(e.to_string(), FaultKind::Transport))?;
                remotes.components.push(Component {
                    index: c,
                    name: name.clone(),
                    host,
                    inputs: Inputs::of(scenario, c),
                    to,
                    from,
                    clock_alive: 0,
                    inputs_alive: 0,
                    outputs_alive: AliveCounter::default(),
                    sent: Instant::now(),
                    terminated: false,
                    bytes: Vec::new(),
                });
            }
            if sent > remote::MAX_SENT_BYTES {
                return Err(names(
                    format!(
                        "the files its components need there are {sent} bytes in all, beyond the {} MiB one host is sent",
                        remote::MAX_SENT_BYTES >> 20
                    ),
                    FaultKind::Transport,
                ));
            }
            let open = Open {
                protocol: remote::REMOTE_PROTOCOL,
                run: run.clone(),
                host: spec.name.clone(),
                components: starts,
            };
            remotes.open(host, &open, sizes, timeout, &names)?;
        }
        Ok(remotes)
    }

    /// Asks host `h`'s agent to start `open`'s components and waits for them to be
    /// ready and reachable.
    fn open(
        &mut self,
        h: usize,
        open: &Open,
        sizes: net::floor::Sizes,
        timeout: Duration,
        names: &dyn Fn(String, FaultKind) -> Vec<Fault>,
    ) -> Result<(), Vec<Fault>> {
        let host = &self.hosts[h];
        let deadline = Instant::now() + timeout;
        let request = open.encode();
        let not_in_time = || {
            names(
                format!(
                    "its agent did not start the components within the start-up timeout of {} s",
                    timeout.as_secs_f64()
                ),
                FaultKind::TimedOut,
            )
        };
        // The agent's answer comes once its components are ready; until its queryable
        // is known here, a request finds nobody and is made again.
        let reply = loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(not_in_time());
            }
            match host.link.request(remote::OPEN_KEY, &request, left) {
                Ok(Some(bytes)) => break bytes,
                Ok(None) => std::thread::sleep(Duration::from_millis(50)),
                Err(e) => return Err(names(e.to_string(), FaultKind::Transport)),
            }
        };
        match OpenReply::decode(&reply).map_err(|e| names(e.to_string(), FaultKind::Transport))? {
            OpenReply::Accepted => {}
            OpenReply::Refused {
                component,
                reason,
                detail,
            } => {
                let kind = kind_of(reason);
                return Err(match component {
                    Some(c) => vec![Fault {
                        detail: format!("host '{}' refuses component '{c}': {detail}", host.name),
                        component: c,
                        kind,
                    }],
                    None => names(format!("its agent refuses the run: {detail}"), kind),
                });
            }
        }
        // Its receivers were declared before it answered: known here in a moment.
        for c in self.components.iter().filter(|c| c.host == h) {
            while !c.to.is_heard().unwrap_or(false) {
                if Instant::now() > deadline {
                    return Err(not_in_time());
                }
                std::thread::sleep(Duration::from_millis(2));
            }
        }
        // Like for like: the payloads of its largest tick and answer.
        let floor = net::floor::round_trips_sized(
            &host.link,
            &remote::floor_name(&open.run),
            FLOOR_ROUND_TRIPS,
            sizes,
            // Each round trip within the step timeout: a link lost meanwhile is named soon.
            deadline
                .saturating_duration_since(Instant::now())
                .min(self.step_timeout)
                .max(Duration::from_millis(100)),
        )
        .map_err(|e| {
            names(
                format!("measuring zenoh's round trip: {e}"),
                FaultKind::Transport,
            )
        })?;
        let host = &mut self.hosts[h];
        for t in floor {
            host.floor.record(t);
        }
        host.floor_sizes = sizes;
        Ok(())
    }

    /// zenoh's floor again over the link of each host whose components all still run.
    /// A failure is left to the termination that follows to name.
    fn floor_at_end(&mut self) {
        for (h, host) in self.hosts.iter_mut().enumerate() {
            let live = self
                .components
                .iter()
                .filter(|c| c.host == h)
                .all(|c| !c.terminated);
            if host.lost.is_some() || !live || host.floor.count() == 0 {
                continue;
            }
            let floor = net::floor::round_trips_sized(
                &host.link,
                &host.floor_name,
                FLOOR_ROUND_TRIPS,
                host.floor_sizes,
                self.step_timeout,
            );
            for t in floor.into_iter().flatten() {
                host.floor.record(t);
            }
        }
    }

    /// The place of scenario component `c` among the remote ones.
    pub fn index_of(&self, c: usize) -> Option<usize> {
        self.components.iter().position(|r| r.index == c)
    }

    pub fn len(&self) -> usize {
        self.components.len()
    }

    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// The scenario index of remote component `r`.
    pub fn component(&self, r: usize) -> usize {
        self.components[r].index
    }

    /// Gathers remote component `r`'s inputs from the outputs of the instant.
    pub fn gather(&mut self, r: usize, outputs: &[Vec<f64>]) -> Result<(), Fault> {
        let host = &self.hosts[self.components[r].host];
        let c = &mut self.components[r];
        c.inputs
            .gather(outputs)
            .map_err(|f| fault(&c.name, f.kind, host, f.detail))
    }

    pub fn set_override(
        &mut self,
        r: usize,
        port: scenario::overrides::Port,
        value: Option<f64>,
    ) -> Result<(), Fault> {
        let c = &mut self.components[r];
        c.inputs.held.set(port, value).map_err(|e| Fault {
            component: c.name.clone(),
            kind: FaultKind::Failed,
            detail: e.to_string(),
        })
    }

    /// Sends remote component `r` a tick: for a step, with the inputs gathered last.
    pub fn send(
        &mut self,
        r: usize,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), Fault> {
        let host = &self.hosts[self.components[r].host];
        let c = &mut self.components[r];
        if let Some(why) = &host.lost {
            return Err(fault(&c.name, FaultKind::Transport, host, why));
        }
        c.clock_alive += 1;
        let mut clock = Clock {
            alive: c.clock_alive,
            step,
            time,
            step_size,
            op: op as u32,
            continuous: u32::from(continuous),
            crc: 0,
            reserved: 0,
        };
        clock.crc = integrity::clock_crc(&clock);
        let inputs = (op == Op::Step).then(|| {
            c.inputs_alive += 1;
            let values = c.inputs.values.clone();
            let mut header = OutputHeader {
                instant: step,
                time,
                alive: c.inputs_alive,
                compute_ns: 0,
                stage: Stage::Step as u32,
                count: values.len() as u32,
                crc: 0,
                reserved: 0,
            };
            header.crc = integrity::output_crc(&header, &values);
            (header, values)
        });
        ToAgent::Tick { clock, inputs }.encode(&mut c.bytes);
        c.sent = Instant::now();
        c.to.send(&c.bytes)
            .map_err(|e| fault(&c.name, FaultKind::Transport, host, e))
    }

    /// Waits for remote component `r`'s answer to its last tick (of `stage` at
    /// `instant`), its values into `out` with its output overrides applied.
    pub fn receive(
        &mut self,
        r: usize,
        stage: Stage,
        instant: u64,
        out: &mut [f64],
    ) -> Result<Answer, Fault> {
        let deadline = self.components[r].sent + self.step_timeout + REPORT_SLACK;
        let h = self.components[r].host;
        loop {
            let bytes = {
                let c = &self.components[r];
                let left = deadline.saturating_duration_since(Instant::now());
                c.from.recv_timeout(left.min(PRESENCE_POLL))
            };
            let host = &mut self.hosts[h];
            let c = &mut self.components[r];
            let bytes = match bytes {
                Ok(Some(b)) => b,
                Ok(None) => {
                    if host.lost.is_none() {
                        if let Ok(Some(Seen::Went)) = host.watch.next(Duration::ZERO) {
                            host.lost = Some(format!(
                                "the link to its agent was lost (or the agent ended) while {} was awaited",
                                what(stage, instant)
                            ));
                        }
                    }
                    if let Some(why) = &host.lost {
                        return Err(fault(&c.name, FaultKind::Transport, host, why));
                    }
                    if Instant::now() >= deadline {
                        let detail = format!(
                            "no answer to {} within the step timeout of {} s (and no word from its agent)",
                            what(stage, instant),
                            self.step_timeout.as_secs_f64()
                        );
                        return Err(fault(&c.name, FaultKind::TimedOut, host, detail));
                    }
                    continue;
                }
                Err(e) => return Err(fault(&c.name, FaultKind::Transport, host, e)),
            };
            let round_trip = c.sent.elapsed();
            let message = FromAgent::decode(&bytes)
                .map_err(|e| fault(&c.name, FaultKind::Transport, host, e))?;
            return match message {
                FromAgent::Output {
                    header,
                    values,
                    ended,
                } => {
                    c.outputs_alive
                        .accept(header.alive)
                        .map_err(|e| fault(&c.name, FaultKind::Transport, host, e))?;
                    let got = Stage::from_wire(header.stage);
                    let expected =
                        got == Some(stage) || (stage == Stage::Step && got == Some(Stage::Ended));
                    if !expected || header.instant != instant || values.len() != out.len() {
                        let detail = format!(
                            "sent {got:?} for instant {} with {} values where {} with {} was due",
                            header.instant,
                            values.len(),
                            what(stage, instant),
                            out.len()
                        );
                        return Err(fault(&c.name, FaultKind::Transport, host, detail));
                    }
                    out.copy_from_slice(&values);
                    c.inputs.held.apply_outputs(out);
                    let compute = Duration::from_nanos(header.compute_ns);
                    if stage == Stage::Step {
                        host.network.record(round_trip.saturating_sub(compute));
                    }
                    Ok(Answer {
                        stage: got.unwrap_or(stage),
                        instant: header.instant,
                        time: header.time,
                        compute_ns: header.compute_ns,
                        ended,
                    })
                }
                FromAgent::Fault { reason, detail } => {
                    // The agent has ended it: there is nothing to terminate.
                    c.terminated = true;
                    Err(fault(&c.name, kind_of(reason), host, detail))
                }
                FromAgent::Terminated { .. } => Err(fault(
                    &c.name,
                    FaultKind::Transport,
                    host,
                    format!("said it terminated where {} was due", what(stage, instant)),
                )),
            };
        }
    }

    /// Terminates every remote component still there; what went wrong doing so.
    pub fn terminate(&mut self) -> Vec<Fault> {
        self.floor_at_end();
        let mut faults = Vec::new();
        let mut asked = Vec::new();
        for r in 0..self.components.len() {
            if self.components[r].terminated {
                continue;
            }
            self.components[r].terminated = true;
            if self.hosts[self.components[r].host].lost.is_some() {
                continue;
            }
            if self.send(r, Op::Terminate, 0, 0.0, 0.0, false).is_ok() {
                asked.push(r);
            }
        }
        let deadline = Instant::now() + TERMINATE_WAIT;
        for r in asked {
            let host = &self.hosts[self.components[r].host];
            let c = &self.components[r];
            loop {
                let left = deadline.saturating_duration_since(Instant::now());
                match c.from.recv_timeout(left) {
                    Ok(Some(bytes)) => match FromAgent::decode(&bytes) {
                        Ok(FromAgent::Terminated { message }) => {
                            if !message.is_empty() {
                                faults.push(fault(
                                    &c.name,
                                    FaultKind::Failed,
                                    host,
                                    format!("terminate: {message}"),
                                ));
                            }
                            break;
                        }
                        Ok(FromAgent::Fault { reason, detail }) => {
                            faults.push(fault(&c.name, kind_of(reason), host, detail));
                            break;
                        }
                        // A late answer to a step given up on.
                        Ok(FromAgent::Output { .. }) => {}
                        Err(e) => {
                            faults.push(fault(&c.name, FaultKind::Transport, host, e));
                            break;
                        }
                    },
                    Ok(None) | Err(_) => {
                        faults.push(fault(
                            &c.name,
                            FaultKind::TimedOut,
                            host,
                            format!(
                                "did not say it terminated within {} s",
                                TERMINATE_WAIT.as_secs()
                            ),
                        ));
                        break;
                    }
                }
            }
        }
        faults
    }

    /// Per host, the network part of its hand-offs beside zenoh's floor.
    pub fn network(&self) -> Vec<NetworkFigures> {
        self.hosts
            .iter()
            .map(|h| NetworkFigures {
                host: h.name.clone(),
                endpoint: h.endpoint.clone(),
                hand_offs: h.network.count(),
                p50_us: quantile(&h.network, 0.5),
                p99_us: quantile(&h.network, 0.99),
                floor_p50_us: quantile(&h.floor, 0.5),
                floor_p99_us: quantile(&h.floor, 0.99),
                floor_round_trips: h.floor.count(),
                hand_off_times: h.network.clone(),
                floor_times: h.floor.clone(),
            })
            .collect()
    }
}

/// The bytes of a step's tick to a component wired as `wiring` and of its answer.
fn hand_off_sizes(wiring: &transport::wiring::ComponentWiring) -> net::floor::Sizes {
    let clock = Clock {
        alive: 0,
        step: 0,
        time: 0.0,
        step_size: 0.0,
        op: Op::Step as u32,
        continuous: 0,
        crc: 0,
        reserved: 0,
    };
    let mut tick = Vec::new();
    ToAgent::Tick {
        clock,
        inputs: Some((OutputHeader::default(), vec![0.0; wiring.inputs.len()])),
    }
    .encode(&mut tick);
    let mut answer = Vec::new();
    FromAgent::Output {
        header: OutputHeader::default(),
        values: vec![0.0; wiring.outputs],
        ended: None,
    }
    .encode(&mut answer);
    net::floor::Sizes {
        ping: tick.len(),
        pong: answer.len(),
    }
}

fn quantile(recorder: &LatencyRecorder, q: f64) -> f64 {
    if recorder.count() == 0 {
        0.0
    } else {
        recorder.quantile_us(q)
    }
}

fn what(stage: Stage, instant: u64) -> String {
    match stage {
        Stage::Init => "its initial outputs".to_string(),
        _ => format!("its outputs of instant {instant}"),
    }
}

/// Why a component cannot be started on another host.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum Unstartable {
    #[error("its kind's argument {0:?} is not UTF-8")]
    NotUtf8(std::ffi::OsString),
    #[error("{path} is to be sent there, but {why}")]
    File {
        path: std::path::PathBuf,
        why: String,
    },
}

/// The file at `path`, read to be sent (bounded before it is read).
fn read_sent(path: &std::path::Path) -> Result<Vec<u8>, Unstartable> {
    let fail = |why: String| Unstartable::File {
        path: path.to_path_buf(),
        why,
    };
    let size = std::fs::metadata(path)
        .map_err(|e| fail(format!("cannot be read: {e}")))?
        .len();
    if size > remote::MAX_SENT_BYTES {
        return Err(fail(format!(
            "it is {size} bytes, beyond the {} MiB an agent is sent",
            remote::MAX_SENT_BYTES >> 20
        )));
    }
    std::fs::read(path).map_err(|e| fail(format!("cannot be read: {e}")))
}

/// What host's agent needs to start scenario component `c`.
fn component_start(
    scenario: &Scenario,
    wiring: &Wiring,
    c: usize,
    idle_timeout: Duration,
) -> Result<ComponentStart, Unstartable> {
    let spec = &scenario.components[c];
    let utf8 = |arguments: Vec<std::ffi::OsString>| {
        arguments
            .into_iter()
            .map(|a| a.into_string().map_err(Unstartable::NotUtf8))
            .collect::<Result<Vec<_>, _>>()
    };
    let (arguments, command, file) = match (spec.kind.on_another_host(), spec.kind.process()) {
        // The agent runs it if its allowlist has it (it described it when the scenario
        // was loaded, see kind_external::remote).
        (_, scenario::kinds::ProcessEntry::Program { command }) => {
            (Vec::new(), Some(command), None)
        }
        (Some(entry), _) => {
            let bytes = read_sent(&entry.file)?;
            let name = entry
                .file
                .file_name()
                .and_then(|n| n.to_str())
                .filter(|n| remote::valid_file_name(n))
                .ok_or_else(|| Unstartable::File {
                    path: entry.file.clone(),
                    why: "its name is not a plain UTF-8 file name".into(),
                })?
                .to_string();
            let file = SentFile {
                name,
                size: bytes.len() as u64,
                sha256: remote::sha256_hex(&bytes),
                argument: entry.file_argument,
                bytes,
            };
            (utf8(entry.arguments)?, None, Some(file))
        }
        (None, scenario::kinds::ProcessEntry::Own { arguments }) => (utf8(arguments)?, None, None),
    };
    let parameters = scenario::params_file::to_string(&spec.parameters);
    Ok(ComponentStart {
        index: c,
        kind: spec.kind.name().to_string(),
        role: spec.description.role.as_str().to_string(),
        arguments,
        command,
        parameters,
        wiring: wiring.components[c].clone(),
        fingerprint: spec.kind.fingerprint(),
        wait: scenario.run.wait.as_str().to_string(),
        startup_timeout_s: scenario.run.startup_timeout.as_secs_f64(),
        step_timeout_s: scenario.run.step_timeout.as_secs_f64(),
        idle_timeout_s: idle_timeout.as_secs_f64(),
        file,
    })
}

impl Drop for Remotes {
    /// A session whose link was lost closes on a thread of its own: its close waits on
    /// the dead link for seconds, and the run's end must not.
    fn drop(&mut self) {
        for host in std::mem::take(&mut self.hosts) {
            if host.lost.is_some() {
                let _ = std::thread::Builder::new()
                    .name("zenoh-close".into())
                    .spawn(move || drop(host));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_to_send_is_bounded_before_it_is_read() {
        let dir = std::env::temp_dir().join(format!("hosting-sent-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let big = dir.join("big.fmu");
        // Sparse: nothing of it is written.
        let file = std::fs::File::create(&big).unwrap();
        file.set_len(remote::MAX_SENT_BYTES + 1).unwrap();
        let why = read_sent(&big).unwrap_err().to_string();
        assert!(
            why.contains("big.fmu") && why.contains("beyond the 256 MiB"),
            "{why}"
        );
        let missing = read_sent(&dir.join("gone.fmu")).unwrap_err().to_string();
        assert!(
            missing.contains("gone.fmu") && missing.contains("cannot be read"),
            "{missing}"
        );
        let small = dir.join("small.fmu");
        std::fs::write(&small, b"PK").unwrap();
        assert_eq!(read_sent(&small).unwrap(), b"PK");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
