//! What a run and an `orchestrator agent` say to each other.
//!
//! * Opening: the run asks the agent's queryable [`OPEN_KEY`] with an [`Open`] (JSON: it
//!   happens once) and gets an [`OpenReply`] once every component it asked for is started
//!   and has said Ready, or a refusal saying why. The files a component needs there (an
//!   FMU's archive, [`SentFile`]) follow the JSON in the same request, after a NUL byte:
//!   zenoh fragments a large request and reassembles it (requests block rather than drop
//!   under congestion), up to its 1 GiB message size; [`MAX_SENT_BYTES`] bounds them here.
//! * Stepping: per component, the run publishes [`ToAgent`] on [`to_component`] (the
//!   master's tick and, for a step, the component's inputs as one output sample of the
//!   wire layout, with its alive counter and CRC), and the agent answers on
//!   [`from_component`] with a [`FromAgent`]: the component's output sample (same layout,
//!   checked the same way) or a report of what went wrong there.
//! * Liveness: both sides announce a presence ([`orchestrator_presence`],
//!   [`agent_presence`]) and watch the other's: a lost link or a killed side is seen
//!   within the link's lease.

use serde::{Deserialize, Serialize};
use transport::samples::{Clock, OutputHeader};
use transport::wiring::ComponentWiring;

use crate::wire::{self, CLOCK_BYTES};
use crate::NetError;

/// Version of these messages; an agent refuses a run that speaks another.
pub const REMOTE_PROTOCOL: u32 = 2;

/// The agent's queryable for [`Open`].
pub const OPEN_KEY: &str = "simbench/agent/open";

/// Largest [`Open`] an agent reads [bytes] (parameters of a few components), its files
/// aside.
pub const MAX_OPEN_BYTES: usize = 4 << 20;

/// Most bytes of files one [`Open`] carries, all its components' together (FMUs are a
/// few MB; the agent holds them in memory until they are written).
pub const MAX_SENT_BYTES: u64 = 256 << 20;

/// Between an [`Open`]'s JSON and its files' bytes (JSON never has a raw NUL).
const FILES_START: u8 = 0;

/// The SHA-256 of `bytes`, in lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The agent's queryable for [`Describe`]: an external program is described where it
/// runs, when the run's scenario is loaded.
pub const DESCRIBE_KEY: &str = "simbench/agent/describe";

/// Largest [`Describe`] an agent reads [bytes] (a command line).
pub const MAX_DESCRIBE_REQUEST_BYTES: usize = 64 << 10;

pub fn to_component(run: &str, component: &str) -> String {
    format!("simbench/run/{run}/{component}/to")
}

pub fn from_component(run: &str, component: &str) -> String {
    format!("simbench/run/{run}/{component}/from")
}

pub fn orchestrator_presence(run: &str) -> String {
    format!("simbench/run/{run}/orchestrator")
}

pub fn agent_presence(run: &str) -> String {
    format!("simbench/run/{run}/agent")
}

/// The name zenoh's round-trip floor is measured under for a run (see [`crate::floor`]).
pub fn floor_name(run: &str) -> String {
    format!("run-{run}")
}

/// Whether `text` may be a run id or a component name in a key: no key-expression
/// characters (`/`, `*`, `$`, `?`, `#`), not empty, not long.
pub fn valid_key_part(text: &str) -> bool {
    !text.is_empty()
        && text.len() <= 64
        && text
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

/// A run asks an agent to start its components there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Open {
    pub protocol: u32,
    /// The run's id: unique, a key part ([`valid_key_part`]).
    pub run: String,
    /// The host's name in the run's scenario, for messages.
    pub host: String,
    pub components: Vec<ComponentStart>,
}

/// Everything an agent needs to start one component.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentStart {
    /// Its index in the run's scenario.
    pub index: usize,
    /// The kind's name (what the agent's allowlist lists).
    pub kind: String,
    /// `plant`, `controller` or `source`: the process's name.
    pub role: String,
    /// The kind's arguments after `orchestrator component --instance N --kind K`.
    pub arguments: Vec<String>,
    /// An external component's program and its arguments (then `kind` is `external` and
    /// `arguments` empty): the agent runs it, if on its allowlist, as `COMMAND --launch
    /// FILE` in place of `orchestrator component`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<Vec<String>>,
    /// Its parameter file (TOML), as the run wrote it.
    pub parameters: String,
    /// Its place in the run's dataflow (the agent feeds its inputs itself).
    pub wiring: ComponentWiring,
    /// The kind's fingerprint: its Ready must carry the same.
    pub fingerprint: u64,
    /// `blocking`, `yield` or `spin`.
    pub wait: String,
    pub startup_timeout_s: f64,
    pub step_timeout_s: f64,
    pub idle_timeout_s: f64,
    /// A file of the run's machine that its process needs (an FMU's archive), sent along.
    pub file: Option<SentFile>,
}

/// A file sent with an [`Open`] for a component: the agent checks its hash, writes it in
/// the run's private folder under `name`, and puts that copy's path in its arguments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SentFile {
    /// Its file name (no folder): the copy keeps it (an FMU's description names it).
    pub name: String,
    pub size: u64,
    /// SHA-256 of its bytes ([`sha256_hex`]).
    pub sha256: String,
    /// Which of the component's arguments the agent replaces by its copy's path.
    pub argument: usize,
    /// Its bytes, carried after the request's JSON.
    #[serde(skip)]
    pub bytes: Vec<u8>,
}

/// Whether `name` may be a sent file's name: one plain path component.
pub fn valid_file_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 255
        && name != "."
        && name != ".."
        && !name.contains(['/', '\0'])
}

/// The agent's answer to an [`Open`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reply", rename_all = "snake_case")]
pub enum OpenReply {
    /// Every component started and said Ready.
    Accepted,
    /// Nothing runs: why, and the component concerned if one is.
    Refused {
        component: Option<String>,
        reason: Refusal,
        detail: String,
    },
}

/// Why an agent refused or stopped a component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Refusal {
    /// Its kind is not on the agent's allowlist.
    NotAllowed,
    /// The request is malformed or speaks another protocol.
    Malformed,
    /// Its process could not start, or died before it was ready.
    Died,
    /// It did not say Ready within the start-up timeout.
    TimedOut,
    /// Ready with another fingerprint, or a transport failure on the agent.
    Transport,
    /// Its code reported an error.
    Failed,
    /// The file sent for it does not match its hash, or cannot be written there.
    File,
}

/// The run to the agent, per component.
#[derive(Debug, Clone, PartialEq)]
pub enum ToAgent {
    /// A tick of the master's clock; a step's carries the component's inputs.
    Tick {
        clock: Clock,
        inputs: Option<(OutputHeader, Vec<f64>)>,
    },
}

/// The agent to the run, per component.
#[derive(Debug, Clone, PartialEq)]
pub enum FromAgent {
    /// Its output sample of the tick (Init, Step or Ended), and for Ended why.
    Output {
        header: OutputHeader,
        values: Vec<f64>,
        ended: Option<String>,
    },
    /// It terminated (its terminate's error, if any).
    Terminated { message: String },
    /// What went wrong with it there.
    Fault { reason: Refusal, detail: String },
}

/// A run asks an agent to describe an external program there (`COMMAND --describe`),
/// if the program is on its allowlist.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Describe {
    pub protocol: u32,
    /// The host's name in the run's scenario and the component's name, for messages.
    pub host: String,
    pub component: String,
    /// The program and its arguments, as the scenario resolved them.
    pub command: Vec<String>,
}

/// The agent's answer to a [`Describe`].
#[derive(Debug, Clone, PartialEq)]
pub enum DescribeReply {
    /// Exactly what the program printed (its fingerprint is of these bytes).
    Described(Vec<u8>),
    Refused {
        reason: Refusal,
        detail: String,
    },
}

const DESCRIBED: u8 = b'D';
const REFUSED: u8 = b'R';

impl Describe {
    pub fn encode(&self) -> Vec<u8> {
        serde_json::to_vec(self).unwrap_or_default()
    }

    /// A request, once it is one of this protocol naming a program.
    pub fn decode(bytes: &[u8]) -> Result<Describe, NetError> {
        let malformed = |why: String| NetError::Malformed {
            kind: "describe",
            len: bytes.len(),
            why,
        };
        if bytes.len() > MAX_DESCRIBE_REQUEST_BYTES {
            return Err(malformed(format!(
                "at most {MAX_DESCRIBE_REQUEST_BYTES} bytes are read"
            )));
        }
        let describe: Describe =
            serde_json::from_slice(bytes).map_err(|e| malformed(e.to_string()))?;
        if describe.protocol != REMOTE_PROTOCOL {
            return Err(malformed(format!(
                "protocol {} where this agent speaks {REMOTE_PROTOCOL}",
                describe.protocol
            )));
        }
        if describe.command.first().is_none_or(|p| p.is_empty()) {
            return Err(malformed("it names no program".into()));
        }
        Ok(describe)
    }
}

impl DescribeReply {
    /// The printed bytes as they are (a description need not be valid UTF-8 to be
    /// refused the same way as here).
    pub fn encode(&self) -> Vec<u8> {
        match self {
            DescribeReply::Described(printed) => {
                let mut out = Vec::with_capacity(printed.len() + 1);
                out.push(DESCRIBED);
                out.extend_from_slice(printed);
                out
            }
            DescribeReply::Refused { reason, detail } => {
                let mut out = vec![REFUSED];
                out.extend(serde_json::to_vec(&(reason, detail)).unwrap_or_default());
                out
            }
        }
    }

    pub fn decode(bytes: &[u8]) -> Result<DescribeReply, NetError> {
        let malformed = |why: String| NetError::Malformed {
            kind: "describe reply",
            len: bytes.len(),
            why,
        };
        match bytes.split_first() {
            Some((&DESCRIBED, printed)) => Ok(DescribeReply::Described(printed.to_vec())),
            Some((&REFUSED, rest)) => {
                let (reason, detail): (Refusal, String) = serde_json::from_slice(rest)
                    .map_err(|e| malformed(format!("a refusal: {e}")))?;
                Ok(DescribeReply::Refused { reason, detail })
            }
            _ => Err(malformed("not an answer of an agent".into())),
        }
    }
}

const TICK: u8 = b'T';
const OUTPUT: u8 = b'O';
const ENDED: u8 = b'E';
const TERMINATED: u8 = b'X';
const FAULT: u8 = b'F';

impl ToAgent {
    pub fn encode(&self, out: &mut Vec<u8>) {
        let ToAgent::Tick { clock, inputs } = self;
        out.clear();
        out.push(TICK);
        out.extend_from_slice(&wire::encode_clock(clock));
        if let Some((header, values)) = inputs {
            let mut sample = Vec::new();
            wire::encode_output(header, values, &mut sample);
            out.extend_from_slice(&sample);
        }
    }

    /// A message, once its tick's and its sample's length and CRC are right.
    pub fn decode(bytes: &[u8]) -> Result<ToAgent, NetError> {
        let malformed = |why: &str| NetError::Malformed {
            kind: "to-agent",
            len: bytes.len(),
            why: why.to_string(),
        };
        match bytes.first() {
            Some(&TICK) if bytes.len() > CLOCK_BYTES => {
                let clock = wire::decode_clock(&bytes[1..1 + CLOCK_BYTES])?;
                let rest = &bytes[1 + CLOCK_BYTES..];
                let inputs = if rest.is_empty() {
                    None
                } else {
                    let mut values = Vec::new();
                    let header = wire::decode_output(rest, &mut values)?;
                    Some((header, values))
                };
                Ok(ToAgent::Tick { clock, inputs })
            }
            Some(&TICK) => Err(malformed("a tick is cut short")),
            _ => Err(malformed("not a tick")),
        }
    }
}

impl FromAgent {
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.clear();
        match self {
            FromAgent::Output {
                header,
                values,
                ended,
            } => {
                let mut sample = Vec::new();
                wire::encode_output(header, values, &mut sample);
                match ended {
                    None => out.push(OUTPUT),
                    Some(reason) => {
                        out.push(ENDED);
                        out.extend_from_slice(&(reason.len() as u32).to_le_bytes());
                        out.extend_from_slice(reason.as_bytes());
                    }
                }
                out.extend_from_slice(&sample);
            }
            FromAgent::Terminated { message } => {
                out.push(TERMINATED);
                out.extend_from_slice(message.as_bytes());
            }
            FromAgent::Fault { reason, detail } => {
                out.push(FAULT);
                let text = serde_json::to_string(&(reason, detail)).unwrap_or_default();
                out.extend_from_slice(text.as_bytes());
            }
        }
    }

    pub fn decode(bytes: &[u8]) -> Result<FromAgent, NetError> {
        let malformed = |why: String| NetError::Malformed {
            kind: "from-agent",
            len: bytes.len(),
            why,
        };
        let text = |b: &[u8]| {
            String::from_utf8(b.to_vec()).map_err(|_| malformed("text not UTF-8".into()))
        };
        let output = |sample: &[u8], ended: Option<String>| {
            let mut values = Vec::new();
            let header = wire::decode_output(sample, &mut values)?;
            Ok(FromAgent::Output {
                header,
                values,
                ended,
            })
        };
        match bytes.split_first() {
            Some((&OUTPUT, rest)) => output(rest, None),
            Some((&ENDED, rest)) if rest.len() >= 4 => {
                let len = u32::from_le_bytes(rest[..4].try_into().expect("4 bytes")) as usize;
                if rest.len() < 4 + len {
                    return Err(malformed("its reason is cut short".into()));
                }
                let reason = text(&rest[4..4 + len])?;
                output(&rest[4 + len..], Some(reason))
            }
            Some((&TERMINATED, rest)) => Ok(FromAgent::Terminated {
                message: text(rest)?,
            }),
            Some((&FAULT, rest)) => {
                let (reason, detail): (Refusal, String) = serde_json::from_slice(rest)
                    .map_err(|e| malformed(format!("a fault report: {e}")))?;
                Ok(FromAgent::Fault { reason, detail })
            }
            _ => Err(malformed("not a message of an agent".into())),
        }
    }
}

impl Open {
    /// The JSON, then (when a component has a file) a NUL and each file's bytes in the
    /// components' order.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = serde_json::to_vec(self).unwrap_or_default();
        let files: Vec<&SentFile> = self.files().collect();
        if !files.is_empty() {
            out.reserve(1 + files.iter().map(|f| f.bytes.len()).sum::<usize>());
            out.push(FILES_START);
            for f in files {
                out.extend_from_slice(&f.bytes);
            }
        }
        out
    }

    fn files(&self) -> impl Iterator<Item = &SentFile> {
        self.components.iter().filter_map(|c| c.file.as_ref())
    }

    /// A request, once it is one of this protocol with usable names, and its files' sizes
    /// add up (their hashes are the agent's to check, to name the component).
    pub fn decode(request: &[u8]) -> Result<Open, NetError> {
        let malformed = |why: String| NetError::Malformed {
            kind: "open",
            len: request.len(),
            why,
        };
        let (bytes, mut files) = match request.iter().position(|&b| b == FILES_START) {
            Some(at) => (&request[..at], &request[at + 1..]),
            None => (request, &[][..]),
        };
        if bytes.len() > MAX_OPEN_BYTES {
            return Err(malformed(format!(
                "at most {MAX_OPEN_BYTES} bytes are read"
            )));
        }
        if files.len() as u64 > MAX_SENT_BYTES {
            return Err(malformed(format!(
                "its files are {} bytes, beyond the {MAX_SENT_BYTES} an agent takes",
                files.len()
            )));
        }
        // The protocol first, so that another version is named as such.
        #[derive(Deserialize)]
        struct Version {
            protocol: u32,
        }
        let version: Version =
            serde_json::from_slice(bytes).map_err(|e| malformed(e.to_string()))?;
        if version.protocol != REMOTE_PROTOCOL {
            return Err(malformed(format!(
                "protocol {} where this agent speaks {REMOTE_PROTOCOL}",
                version.protocol
            )));
        }
        let mut open: Open = serde_json::from_slice(bytes).map_err(|e| malformed(e.to_string()))?;
        if !valid_key_part(&open.run) {
            return Err(malformed(format!("'{}' is not a run id", open.run)));
        }
        if open.components.is_empty() {
            return Err(malformed("no component to start".into()));
        }
        for c in &open.components {
            if !valid_key_part(&c.wiring.name) {
                return Err(malformed(format!(
                    "'{}' is not a component name",
                    c.wiring.name
                )));
            }
            if c.wiring.inputs.len() != c.wiring.input_starts.len() {
                return Err(malformed(format!(
                    "'{}' has {} inputs and {} start values",
                    c.wiring.name,
                    c.wiring.inputs.len(),
                    c.wiring.input_starts.len()
                )));
            }
            for t in [c.startup_timeout_s, c.step_timeout_s, c.idle_timeout_s] {
                if !(t.is_finite() && t > 0.0 && t <= 1e6) {
                    return Err(malformed(format!(
                        "'{}': a timeout of {t} s",
                        c.wiring.name
                    )));
                }
            }
        }
        for c in &mut open.components {
            let name = &c.wiring.name;
            let Some(file) = &mut c.file else { continue };
            if !valid_file_name(&file.name) {
                return Err(malformed(format!(
                    "'{name}': {:?} is not a file name",
                    file.name
                )));
            }
            if file.argument >= c.arguments.len() {
                return Err(malformed(format!(
                    "'{name}': its file goes in argument {} of {}",
                    file.argument,
                    c.arguments.len()
                )));
            }
            let size = usize::try_from(file.size)
                .ok()
                .filter(|&s| s <= files.len())
                .ok_or_else(|| {
                    malformed(format!(
                        "'{name}': its file of {} bytes is cut short ({} left)",
                        file.size,
                        files.len()
                    ))
                })?;
            let (mine, rest) = files.split_at(size);
            file.bytes = mine.to_vec();
            files = rest;
        }
        if !files.is_empty() {
            return Err(malformed(format!("{} bytes after its files", files.len())));
        }
        Ok(open)
    }
}

impl OpenReply {
    pub fn encode(&self) -> Vec<u8> {
        serde_json::to_vec(self).unwrap_or_default()
    }

    pub fn decode(bytes: &[u8]) -> Result<OpenReply, NetError> {
        serde_json::from_slice(bytes).map_err(|e| NetError::Malformed {
            kind: "open reply",
            len: bytes.len(),
            why: e.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use transport::integrity;
    use transport::samples::{Op, Stage};
    use transport::wiring::{InputWire, Timing, Transform};

    fn clock(op: Op) -> Clock {
        let mut c = Clock {
            alive: 4,
            step: 3,
            time: 0.003,
            step_size: 0.001,
            op: op as u32,
            continuous: 1,
            crc: 0,
            reserved: 0,
        };
        c.crc = integrity::clock_crc(&c);
        c
    }

    fn sample(values: &[f64]) -> OutputHeader {
        let mut h = OutputHeader {
            instant: 3,
            time: 0.003,
            alive: 4,
            compute_ns: 12,
            stage: Stage::Step as u32,
            count: values.len() as u32,
            crc: 0,
            reserved: 0,
        };
        h.crc = integrity::output_crc(&h, values);
        h
    }

    #[test]
    fn ticks_and_outputs_round_trip_and_are_checked() {
        let values = vec![1.5, -0.0];
        let tick = ToAgent::Tick {
            clock: clock(Op::Step),
            inputs: Some((sample(&values), values.clone())),
        };
        let mut bytes = Vec::new();
        tick.encode(&mut bytes);
        assert_eq!(ToAgent::decode(&bytes).unwrap(), tick);
        let mut altered = bytes.clone();
        altered[60] ^= 4;
        assert!(ToAgent::decode(&altered).is_err());
        assert!(ToAgent::decode(&bytes[..10]).is_err());
        let bare = ToAgent::Tick {
            clock: clock(Op::Terminate),
            inputs: None,
        };
        bare.encode(&mut bytes);
        assert_eq!(ToAgent::decode(&bytes).unwrap(), bare);

        for message in [
            FromAgent::Output {
                header: sample(&values),
                values: values.clone(),
                ended: None,
            },
            FromAgent::Output {
                header: sample(&values),
                values: values.clone(),
                ended: Some("reached the end".into()),
            },
            FromAgent::Terminated {
                message: String::new(),
            },
            FromAgent::Fault {
                reason: Refusal::Died,
                detail: "killed by SIGKILL".into(),
            },
        ] {
            message.encode(&mut bytes);
            assert_eq!(FromAgent::decode(&bytes).unwrap(), message);
        }
        assert!(FromAgent::decode(b"E\xff\xff\xff\xff").is_err());
        assert!(FromAgent::decode(b"").is_err());
        assert!(FromAgent::decode(b"Fnot json").is_err());
    }

    fn sample_open() -> Open {
        Open {
            protocol: REMOTE_PROTOCOL,
            run: "r1-abc".into(),
            host: "ecu".into(),
            components: vec![ComponentStart {
                index: 1,
                kind: "pid".into(),
                role: "controller".into(),
                arguments: vec![],
                command: None,
                parameters: "k = 1.0\n".into(),
                wiring: ComponentWiring {
                    name: "controller".into(),
                    timing: Timing::Discrete,
                    outputs: 1,
                    inputs: vec![InputWire::Connected {
                        from: "plant".into(),
                        output: 0,
                        transform: Transform::IDENTITY,
                    }],
                    input_starts: vec![0.0],
                    readers: vec![],
                    wakes: String::new(),
                    wakes_at_last_instant: String::new(),
                    after: String::new(),
                },
                fingerprint: 7,
                wait: "blocking".into(),
                startup_timeout_s: 10.0,
                step_timeout_s: 5.0,
                idle_timeout_s: 30.0,
                file: None,
            }],
        }
    }

    #[test]
    fn an_open_is_checked() {
        let open = sample_open();
        assert_eq!(Open::decode(&open.encode()).unwrap(), open);
        let mut bad = open.clone();
        bad.run = "a/b".into();
        assert!(Open::decode(&bad.encode())
            .unwrap_err()
            .to_string()
            .contains("run id"));
        let mut other = open.clone();
        other.protocol = 99;
        assert!(Open::decode(&other.encode())
            .unwrap_err()
            .to_string()
            .contains("protocol 99"));
        let mut timeouts = open;
        timeouts.components[0].step_timeout_s = f64::NAN;
        assert!(Open::decode(&timeouts.encode()).is_err());
        assert!(Open::decode(b"{").is_err());
        assert!(Open::decode(b"[1,2]").is_err());
    }

    /// A file travels after the JSON and comes back whole; its size, name and argument
    /// are checked (its hash is the agent's to check).
    #[test]
    fn an_open_carries_its_files() {
        let mut open = Open::decode(&sample_open().encode()).unwrap();
        let bytes: Vec<u8> = (0..=255u8).cycle().take(70_000).collect();
        open.components[0].arguments = vec!["--fmu-copy".into(), "/here/x.fmu".into()];
        open.components[0].file = Some(SentFile {
            name: "x.fmu".into(),
            size: bytes.len() as u64,
            sha256: sha256_hex(&bytes),
            argument: 1,
            bytes: bytes.clone(),
        });
        let encoded = open.encode();
        let decoded = Open::decode(&encoded).unwrap();
        assert_eq!(decoded, open);
        assert_eq!(decoded.components[0].file.as_ref().unwrap().bytes, bytes);
        // Cut short, or with bytes left over.
        assert!(Open::decode(&encoded[..encoded.len() - 1])
            .unwrap_err()
            .to_string()
            .contains("cut short"));
        let mut longer = encoded.clone();
        longer.push(7);
        assert!(Open::decode(&longer)
            .unwrap_err()
            .to_string()
            .contains("after its files"));
        for (name, argument) in [("../x.fmu", 1), ("a/b.fmu", 1), ("", 1), ("x.fmu", 2)] {
            let mut bad = open.clone();
            let file = bad.components[0].file.as_mut().unwrap();
            file.name = name.into();
            file.argument = argument;
            assert!(Open::decode(&bad.encode()).is_err(), "{name} {argument}");
        }
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn a_describe_and_its_reply_round_trip_and_are_checked() {
        let describe = Describe {
            protocol: REMOTE_PROTOCOL,
            host: "ecu".into(),
            component: "controller".into(),
            command: vec!["python3".into(), "/opt/x.py".into()],
        };
        assert_eq!(Describe::decode(&describe.encode()).unwrap(), describe);
        let mut empty = describe.clone();
        empty.command.clear();
        assert!(Describe::decode(&empty.encode())
            .unwrap_err()
            .to_string()
            .contains("no program"));
        let mut other = describe;
        other.protocol = REMOTE_PROTOCOL + 1;
        assert!(Describe::decode(&other.encode())
            .unwrap_err()
            .to_string()
            .contains(&format!("protocol {}", REMOTE_PROTOCOL + 1)));
        for reply in [
            DescribeReply::Described(b"{\"kind\": \"x\"}\n\xff".to_vec()),
            DescribeReply::Refused {
                reason: Refusal::NotAllowed,
                detail: "command `x` is not allowed there".into(),
            },
        ] {
            assert_eq!(DescribeReply::decode(&reply.encode()).unwrap(), reply);
        }
        assert!(DescribeReply::decode(b"").is_err());
        assert!(DescribeReply::decode(b"Rnot json").is_err());
    }
}
