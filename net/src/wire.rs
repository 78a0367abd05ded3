//! Samples as the bytes zenoh carries: the layouts of `docs/PROTOCOL.md`, little-endian,
//! byte for byte as in shared memory. Decoding checks the length and the CRC; the alive
//! counter is the receiver's to check (it knows the last one), with
//! [`transport::integrity::AliveCounter`] as over iceoryx2.

use transport::integrity::{self, IntegrityError};
use transport::samples::{Clock, OutputHeader, StatusReport, MAX_MESSAGE_BYTES};

use crate::NetError;

/// Bytes of an [`OutputHeader`]; its values follow.
pub const OUTPUT_HEADER_BYTES: usize = 48;
/// Bytes of a [`Clock`].
pub const CLOCK_BYTES: usize = 48;
/// Bytes of a [`StatusReport`].
pub const STATUS_BYTES: usize = 40 + MAX_MESSAGE_BYTES;

/// An output sample: its header, then its values.
pub fn encode_output(header: &OutputHeader, values: &[f64], out: &mut Vec<u8>) {
    out.clear();
    out.reserve(OUTPUT_HEADER_BYTES + 8 * values.len());
    out.extend_from_slice(&header.instant.to_le_bytes());
    out.extend_from_slice(&header.time.to_le_bytes());
    out.extend_from_slice(&header.alive.to_le_bytes());
    out.extend_from_slice(&header.compute_ns.to_le_bytes());
    out.extend_from_slice(&header.stage.to_le_bytes());
    out.extend_from_slice(&header.count.to_le_bytes());
    out.extend_from_slice(&header.crc.to_le_bytes());
    out.extend_from_slice(&header.reserved.to_le_bytes());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// The header and values of an output payload, once its length and CRC are right; the
/// values are written into `values` (cleared first).
pub fn decode_output(bytes: &[u8], values: &mut Vec<f64>) -> Result<OutputHeader, NetError> {
    const KIND: &str = "output";
    if bytes.len() < OUTPUT_HEADER_BYTES || !(bytes.len() - OUTPUT_HEADER_BYTES).is_multiple_of(8) {
        return Err(NetError::Malformed {
            kind: KIND,
            len: bytes.len(),
            why: format!("expected {OUTPUT_HEADER_BYTES} bytes of header and 8 per value"),
        });
    }
    let header = OutputHeader {
        instant: u64_at(bytes, 0),
        time: f64::from_bits(u64_at(bytes, 8)),
        alive: u64_at(bytes, 16),
        compute_ns: u64_at(bytes, 24),
        stage: u32_at(bytes, 32),
        count: u32_at(bytes, 36),
        crc: u32_at(bytes, 40),
        reserved: u32_at(bytes, 44),
    };
    let held = (bytes.len() - OUTPUT_HEADER_BYTES) / 8;
    if header.count as usize != held {
        return Err(NetError::Integrity {
            kind: KIND,
            source: IntegrityError::Count {
                counted: header.count as usize,
                held,
            },
        });
    }
    values.clear();
    values.extend(
        bytes[OUTPUT_HEADER_BYTES..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))),
    );
    integrity::check_crc(header.crc, integrity::output_crc(&header, values))
        .map_err(|source| NetError::Integrity { kind: KIND, source })?;
    Ok(header)
}

/// A clock tick.
pub fn encode_clock(clock: &Clock) -> [u8; CLOCK_BYTES] {
    let mut b = [0u8; CLOCK_BYTES];
    b[0..8].copy_from_slice(&clock.alive.to_le_bytes());
    b[8..16].copy_from_slice(&clock.step.to_le_bytes());
    b[16..24].copy_from_slice(&clock.time.to_le_bytes());
    b[24..32].copy_from_slice(&clock.step_size.to_le_bytes());
    b[32..36].copy_from_slice(&clock.op.to_le_bytes());
    b[36..40].copy_from_slice(&clock.continuous.to_le_bytes());
    b[40..44].copy_from_slice(&clock.crc.to_le_bytes());
    b[44..48].copy_from_slice(&clock.reserved.to_le_bytes());
    b
}

/// A clock tick, once its length and CRC are right.
pub fn decode_clock(bytes: &[u8]) -> Result<Clock, NetError> {
    const KIND: &str = "clock";
    if bytes.len() != CLOCK_BYTES {
        return Err(NetError::Malformed {
            kind: KIND,
            len: bytes.len(),
            why: format!("a tick is {CLOCK_BYTES} bytes"),
        });
    }
    let clock = Clock {
        alive: u64_at(bytes, 0),
        step: u64_at(bytes, 8),
        time: f64::from_bits(u64_at(bytes, 16)),
        step_size: f64::from_bits(u64_at(bytes, 24)),
        op: u32_at(bytes, 32),
        continuous: u32_at(bytes, 36),
        crc: u32_at(bytes, 40),
        reserved: u32_at(bytes, 44),
    };
    integrity::check_crc(clock.crc, integrity::clock_crc(&clock))
        .map_err(|source| NetError::Integrity { kind: KIND, source })?;
    Ok(clock)
}

/// A status report.
pub fn encode_status(report: &StatusReport) -> [u8; STATUS_BYTES] {
    let mut b = [0u8; STATUS_BYTES];
    b[0..8].copy_from_slice(&report.alive.to_le_bytes());
    b[8..16].copy_from_slice(&report.fingerprint.to_le_bytes());
    b[16..24].copy_from_slice(&report.step.to_le_bytes());
    b[24..28].copy_from_slice(&report.pid.to_le_bytes());
    b[28..32].copy_from_slice(&report.kind.to_le_bytes());
    b[32..36].copy_from_slice(&report.message_len.to_le_bytes());
    b[36..40].copy_from_slice(&report.crc.to_le_bytes());
    b[40..].copy_from_slice(&report.message);
    b
}

/// A status report, once its length and CRC are right.
pub fn decode_status(bytes: &[u8]) -> Result<StatusReport, NetError> {
    const KIND: &str = "status";
    if bytes.len() != STATUS_BYTES {
        return Err(NetError::Malformed {
            kind: KIND,
            len: bytes.len(),
            why: format!("a report is {STATUS_BYTES} bytes"),
        });
    }
    let mut message = [0u8; MAX_MESSAGE_BYTES];
    message.copy_from_slice(&bytes[40..]);
    let report = StatusReport {
        alive: u64_at(bytes, 0),
        fingerprint: u64_at(bytes, 8),
        step: u64_at(bytes, 16),
        pid: u32_at(bytes, 24),
        kind: u32_at(bytes, 28),
        message_len: u32_at(bytes, 32),
        crc: u32_at(bytes, 36),
        message,
    };
    if report.message_len as usize > MAX_MESSAGE_BYTES {
        return Err(NetError::Malformed {
            kind: KIND,
            len: bytes.len(),
            why: format!(
                "its message is {} bytes long, at most {MAX_MESSAGE_BYTES} fit",
                report.message_len
            ),
        });
    }
    integrity::check_crc(report.crc, integrity::status_crc(&report))
        .map_err(|source| NetError::Integrity { kind: KIND, source })?;
    Ok(report)
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use transport::samples::{encode_message, Op, Stage, StatusKind};

    fn output(values: &[f64]) -> OutputHeader {
        let mut h = OutputHeader {
            instant: 41,
            time: 0.041,
            alive: 42,
            compute_ns: 900,
            stage: Stage::Step as u32,
            count: values.len() as u32,
            crc: 0,
            reserved: 0,
        };
        h.crc = integrity::output_crc(&h, values);
        h
    }

    #[test]
    fn outputs_round_trip_bit_for_bit() {
        let values = [0.1, -0.0, f64::NAN, 1e300, f64::MIN_POSITIVE / 2.0];
        let header = output(&values);
        let mut bytes = Vec::new();
        encode_output(&header, &values, &mut bytes);
        assert_eq!(bytes.len(), OUTPUT_HEADER_BYTES + 8 * values.len());
        let mut back = Vec::new();
        assert_eq!(decode_output(&bytes, &mut back).unwrap(), header);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&values));
    }

    #[test]
    fn the_bytes_are_the_shared_memory_layout() {
        // The header as it lies in shared memory (repr(C), little-endian on x86_64).
        assert_eq!(std::mem::size_of::<OutputHeader>(), OUTPUT_HEADER_BYTES);
        assert_eq!(std::mem::size_of::<Clock>(), CLOCK_BYTES);
        assert_eq!(std::mem::size_of::<StatusReport>(), STATUS_BYTES);
        let values = [2.5];
        let header = output(&values);
        let mut bytes = Vec::new();
        encode_output(&header, &values, &mut bytes);
        assert_eq!(&bytes[16..24], &42u64.to_le_bytes());
        assert_eq!(&bytes[40..44], &header.crc.to_le_bytes());
    }

    #[test]
    fn a_flipped_bit_or_a_wrong_length_is_refused() {
        let values = [1.0, 2.0];
        let mut bytes = Vec::new();
        encode_output(&output(&values), &values, &mut bytes);
        let mut back = Vec::new();
        for at in [0, 9, 33, 50, bytes.len() - 1] {
            let mut altered = bytes.clone();
            altered[at] ^= 0x10;
            let e = decode_output(&altered, &mut back).unwrap_err().to_string();
            assert!(e.contains("CRC") || e.contains("counts"), "byte {at}: {e}");
        }
        let e = decode_output(&bytes[..bytes.len() - 8], &mut back).unwrap_err();
        assert!(e.to_string().contains("counts 2 values"), "{e}");
        let e = decode_output(&bytes[..20], &mut back).unwrap_err();
        assert!(e.to_string().contains("20 bytes"), "{e}");
    }

    #[test]
    fn clocks_and_reports_round_trip_and_are_checked() {
        let mut clock = Clock {
            alive: 3,
            step: 2,
            time: 0.002,
            step_size: 0.001,
            op: Op::Step as u32,
            continuous: 1,
            crc: 0,
            reserved: 0,
        };
        clock.crc = integrity::clock_crc(&clock);
        let bytes = encode_clock(&clock);
        assert_eq!(decode_clock(&bytes).unwrap(), clock);
        let mut altered = bytes;
        altered[8] ^= 1;
        assert!(decode_clock(&altered).is_err());
        assert!(decode_clock(&bytes[..47]).is_err());

        let mut message = [0u8; MAX_MESSAGE_BYTES];
        let message_len = encode_message("plant: step failed", &mut message);
        let mut report = StatusReport {
            alive: 1,
            fingerprint: 0xfeed,
            step: 9,
            pid: 77,
            kind: StatusKind::Failed as u32,
            message_len,
            crc: 0,
            message,
        };
        report.crc = integrity::status_crc(&report);
        let bytes = encode_status(&report);
        let back = decode_status(&bytes).unwrap();
        assert_eq!(back.message(), "plant: step failed");
        assert_eq!((back.pid, back.step, back.crc), (77, 9, report.crc));
        let mut altered = bytes;
        altered[41] ^= 1;
        assert!(decode_status(&altered).is_err());
    }
}
