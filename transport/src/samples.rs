//! The fixed-layout samples of a run. They live in shared memory, are loaned and written in
//! place, and carry an explicit type name with a layout version: iceoryx2 only checks
//! name, size and alignment, so a layout change must bump the version.
//!
//! * [`OutputHeader`] + `[f64]`: a component's outputs at one instant, on `<name>/out`;
//!   the slice has exactly as many values as the component has outputs.
//! * [`Clock`]: the master's tick, on `master/clock` (initialise, step k, terminate).
//! * [`StatusReport`]: a component's hand-shake (`Ready` with its model-description
//!   fingerprint), its failures with their message, and its end, on `<name>/status`.
//!
//! Every sample is protected end to end, as automotive E2E profiles do: an alive counter
//! (1, 2, 3 … per publisher) and a CRC-32 (IEEE 802.3, as zlib computes it) over the
//! header fields before `crc`, little-endian, then the payload bytes. A receiver checks
//! both ([`crate::integrity`]).
//!
//! All integers and floats are little-endian (the machines are x86_64); `docs/PROTOCOL.md`
//! gives the byte offsets.

use iceoryx2::prelude::ZeroCopySend;

/// The version of the protocol (launch file, services, layouts, sequence).
pub const PROTOCOL_VERSION: u32 = 3;

/// Longest failure message a component can report, in bytes of UTF-8.
pub const MAX_MESSAGE_BYTES: usize = 240;

/// What a sample on `<name>/out` is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Stage {
    /// The outputs after `initialize(t_0)`.
    Init = 1,
    /// The outputs of `do_step(t_k, h)`: at `t_k` for a discrete component, at `t_{k+1}`
    /// for a continuous one (see [`OutputHeader::instant`]).
    Step = 2,
    /// The component failed on this step; no values. Its consumers do not step.
    Failed = 3,
    /// The outputs of a step after which the component asks to end the simulation (its
    /// `EndRequested` status report, sent just before, says why). Readers use them as a
    /// `Step` sample; `time` is where they are valid: the instant's, or earlier when the
    /// component stopped within the step.
    Ended = 4,
}

impl Stage {
    pub fn from_wire(raw: u32) -> Option<Stage> {
        [Stage::Init, Stage::Step, Stage::Failed, Stage::Ended]
            .into_iter()
            .find(|s| *s as u32 == raw)
    }
}

/// The user header of an output sample.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("simbench.OutputHeader.v3")]
pub struct OutputHeader {
    /// The step counter `j` of the values' instant `t_j`.
    pub instant: u64,
    /// `t_j = t_0 + j·h` [s], as the master computed it.
    pub time: f64,
    /// E2E alive counter: 1 for the publisher's first sample, then +1 per sample.
    pub alive: u64,
    /// Time the lifecycle call that produced the values took [ns].
    pub compute_ns: u64,
    /// A [`Stage`].
    pub stage: u32,
    /// Number of values in the slice.
    pub count: u32,
    /// CRC-32 over the fields above and the values.
    pub crc: u32,
    pub reserved: u32,
}

/// What the master asks of every component.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Op {
    /// Enter the run at `time` with the inputs' start values.
    Initialize = 1,
    /// Step `step`: `do_step(time, step_size)` with the inputs at `time`.
    Step = 2,
    /// Terminate and exit.
    Terminate = 3,
}

impl Op {
    pub fn from_wire(raw: u32) -> Option<Op> {
        [Op::Initialize, Op::Step, Op::Terminate]
            .into_iter()
            .find(|op| *op as u32 == raw)
    }
}

/// The master's tick on `master/clock`.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("simbench.Clock.v3")]
pub struct Clock {
    /// E2E alive counter of the master's ticks.
    pub alive: u64,
    /// Step counter `k`.
    pub step: u64,
    /// `t_k = t_0 + k·h` [s], computed by the master from the step counter.
    pub time: f64,
    /// `h` [s].
    pub step_size: f64,
    /// An [`Op`].
    pub op: u32,
    /// 1 when the continuous components step too; 0 at the last instant `t_N`, where only
    /// the discrete components produce the row's values.
    pub continuous: u32,
    pub crc: u32,
    pub reserved: u32,
}

/// What a status report says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum StatusKind {
    /// Connected, configured, every port made; sent once, unasked.
    Ready = 1,
    /// A lifecycle call failed; `message` says why.
    Failed = 2,
    /// Terminated; the process exits next. A message is a failure of `terminate`.
    Terminated = 3,
    /// The component asks to end the simulation after this step; `message` says why. Its
    /// `Ended` output sample follows.
    EndRequested = 4,
}

impl StatusKind {
    pub fn from_wire(raw: u32) -> Option<StatusKind> {
        [
            StatusKind::Ready,
            StatusKind::Failed,
            StatusKind::Terminated,
            StatusKind::EndRequested,
        ]
        .into_iter()
        .find(|s| *s as u32 == raw)
    }
}

/// A component's report on `<name>/status`.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("simbench.Status.v3")]
pub struct StatusReport {
    /// E2E alive counter of this component's reports.
    pub alive: u64,
    /// The component's model-description fingerprint, so that the master can refuse a
    /// component built from other code.
    pub fingerprint: u64,
    /// The step the report is about.
    pub step: u64,
    /// The component's process id.
    pub pid: u32,
    /// A [`StatusKind`].
    pub kind: u32,
    pub message_len: u32,
    pub crc: u32,
    pub message: [u8; MAX_MESSAGE_BYTES],
}

impl StatusReport {
    /// The message, as far as it is valid UTF-8.
    pub fn message(&self) -> String {
        let len = (self.message_len as usize).min(MAX_MESSAGE_BYTES);
        String::from_utf8_lossy(&self.message[..len]).into_owned()
    }
}

/// Copies `text` into a fixed message buffer, cut at a character boundary; returns the
/// bytes used.
pub fn encode_message(text: &str, buffer: &mut [u8; MAX_MESSAGE_BYTES]) -> u32 {
    let mut end = text.len().min(MAX_MESSAGE_BYTES);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    buffer[..end].copy_from_slice(&text.as_bytes()[..end]);
    buffer[end..].fill(0);
    end as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_codes_round_trip() {
        for op in [Op::Initialize, Op::Step, Op::Terminate] {
            assert_eq!(Op::from_wire(op as u32), Some(op));
        }
        for s in [Stage::Init, Stage::Step, Stage::Failed] {
            assert_eq!(Stage::from_wire(s as u32), Some(s));
        }
        for s in [
            StatusKind::Ready,
            StatusKind::Failed,
            StatusKind::Terminated,
        ] {
            assert_eq!(StatusKind::from_wire(s as u32), Some(s));
        }
        assert_eq!(Op::from_wire(0), None);
        assert_eq!(Stage::from_wire(99), None);
        assert_eq!(StatusKind::from_wire(7), None);
    }

    #[test]
    fn messages_are_cut_at_char_boundaries() {
        let mut buffer = [0u8; MAX_MESSAGE_BYTES];
        let text = "é".repeat(200);
        let len = encode_message(&text, &mut buffer) as usize;
        assert!(len <= MAX_MESSAGE_BYTES);
        assert!(std::str::from_utf8(&buffer[..len]).is_ok());
    }

    #[test]
    fn layouts_are_fixed() {
        // docs/PROTOCOL.md gives these sizes and offsets.
        assert_eq!(std::mem::size_of::<OutputHeader>(), 48);
        assert_eq!(std::mem::size_of::<Clock>(), 48);
        assert_eq!(std::mem::size_of::<StatusReport>(), 40 + MAX_MESSAGE_BYTES);
        assert_eq!(std::mem::align_of::<OutputHeader>(), 8);
        assert_eq!(std::mem::align_of::<StatusReport>(), 8);
    }
}
