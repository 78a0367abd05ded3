//! End-to-end protection of every sample, in the spirit of the AUTOSAR E2E profiles: the
//! writer stamps an alive counter and a CRC-32 over the header fields before `crc` and the
//! payload; every reader recomputes the CRC and checks that the counter moved by exactly
//! one. A sample altered in shared memory, lost, repeated or written by a stranger is
//! refused with what was wrong. (It detects corruption and meddling by mistake; a
//! determined writer that recomputes the CRC is not kept out by a checksum.)

use crate::samples::{Clock, OutputHeader, StatusReport};

/// CRC-32 of an output sample: its header fields before `crc`, then its values.
pub fn output_crc(header: &OutputHeader, values: &[f64]) -> u32 {
    let mut bytes = [0u8; 40];
    bytes[0..8].copy_from_slice(&header.instant.to_le_bytes());
    bytes[8..16].copy_from_slice(&header.time.to_le_bytes());
    bytes[16..24].copy_from_slice(&header.alive.to_le_bytes());
    bytes[24..32].copy_from_slice(&header.compute_ns.to_le_bytes());
    bytes[32..36].copy_from_slice(&header.stage.to_le_bytes());
    bytes[36..40].copy_from_slice(&header.count.to_le_bytes());
    let mut hasher = crc32fast::Hasher::new();
    hasher.update(&bytes);
    hasher.update(bytemuck::cast_slice(values));
    hasher.finalize()
}

/// CRC-32 of a clock tick: its fields before `crc`.
pub fn clock_crc(clock: &Clock) -> u32 {
    let mut bytes = [0u8; 40];
    bytes[0..8].copy_from_slice(&clock.alive.to_le_bytes());
    bytes[8..16].copy_from_slice(&clock.step.to_le_bytes());
    bytes[16..24].copy_from_slice(&clock.time.to_le_bytes());
    bytes[24..32].copy_from_slice(&clock.step_size.to_le_bytes());
    bytes[32..36].copy_from_slice(&clock.op.to_le_bytes());
    bytes[36..40].copy_from_slice(&clock.continuous.to_le_bytes());
    crc32fast::hash(&bytes)
}

/// CRC-32 of a status report: its fields before `crc`, then the used message bytes.
pub fn status_crc(report: &StatusReport) -> u32 {
    let mut bytes = [0u8; 36];
    bytes[0..8].copy_from_slice(&report.alive.to_le_bytes());
    bytes[8..16].copy_from_slice(&report.fingerprint.to_le_bytes());
    bytes[16..24].copy_from_slice(&report.step.to_le_bytes());
    bytes[24..28].copy_from_slice(&report.pid.to_le_bytes());
    bytes[28..32].copy_from_slice(&report.kind.to_le_bytes());
    bytes[32..36].copy_from_slice(&report.message_len.to_le_bytes());
    let len = (report.message_len as usize).min(report.message.len());
    let mut hasher = crc32fast::Hasher::new();
    hasher.update(&bytes);
    hasher.update(&report.message[..len]);
    hasher.finalize()
}

/// The reader's side of an alive counter: the next sample must carry the last one + 1.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AliveCounter {
    last: u64,
}

impl AliveCounter {
    /// Accepts `alive` if it is the next count; otherwise says what happened.
    pub fn accept(&mut self, alive: u64) -> Result<(), IntegrityError> {
        let expected = self.last.wrapping_add(1);
        if alive == expected {
            self.last = alive;
            return Ok(());
        }
        Err(if alive <= self.last {
            IntegrityError::AliveRepeated {
                alive,
                last: self.last,
            }
        } else {
            IntegrityError::AliveJumped {
                last: self.last,
                alive,
                lost: alive - expected,
            }
        })
    }
}

/// Checks a received CRC against the one computed; the error says both.
pub fn check_crc(received: u32, computed: u32) -> Result<(), IntegrityError> {
    if received == computed {
        Ok(())
    } else {
        Err(IntegrityError::Crc { received, computed })
    }
}

/// Why a sample fails its end-to-end check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegrityError {
    /// The CRC carried is not the CRC of the content.
    Crc { received: u32, computed: u32 },
    /// The alive counter did not move forward.
    AliveRepeated { alive: u64, last: u64 },
    /// The alive counter skipped `lost` samples.
    AliveJumped { last: u64, alive: u64, lost: u64 },
    /// The header counts more values than the sample holds.
    Count { counted: usize, held: usize },
}

impl std::fmt::Display for IntegrityError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IntegrityError::Crc { received, computed } => write!(
                f,
                "CRC {received:#010x} does not match the content ({computed:#010x}): the sample was altered after it was written"
            ),
            IntegrityError::AliveRepeated { alive, last } => {
                write!(f, "alive counter {alive} repeats or goes back (last {last})")
            }
            IntegrityError::AliveJumped { last, alive, lost } => write!(
                f,
                "alive counter jumped from {last} to {alive}: {lost} sample(s) lost"
            ),
            IntegrityError::Count { counted, held } => {
                write!(f, "header counts {counted} values, the sample holds {held}")
            }
        }
    }
}

impl std::error::Error for IntegrityError {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::Stage;

    fn header(values: &[f64]) -> OutputHeader {
        OutputHeader {
            instant: 7,
            time: 0.007,
            alive: 8,
            compute_ns: 1234,
            stage: Stage::Step as u32,
            count: values.len() as u32,
            crc: 0,
            reserved: 0,
        }
    }

    #[test]
    fn the_crc_is_zlibs_crc32() {
        // The check value of CRC-32/ISO-HDLC, which zlib and Python's binascii compute.
        assert_eq!(crc32fast::hash(b"123456789"), 0xcbf4_3926);
    }

    #[test]
    fn any_changed_bit_changes_the_crc() {
        let values = [0.1, -2.5, 6.0_f64.to_radians()];
        let h = header(&values);
        let crc = output_crc(&h, &values);
        let mut altered = values;
        altered[2] = f64::from_bits(altered[2].to_bits() ^ 1);
        assert_ne!(output_crc(&h, &altered), crc);
        let mut later = h;
        later.instant += 1;
        assert_ne!(output_crc(&later, &values), crc);
        assert!(check_crc(crc, output_crc(&h, &values)).is_ok());
        assert!(check_crc(crc, output_crc(&h, &altered)).is_err());
    }

    #[test]
    fn the_alive_counter_finds_lost_and_repeated_samples() {
        let mut counter = AliveCounter::default();
        assert!(counter.accept(1).is_ok());
        assert!(counter.accept(2).is_ok());
        let lost = counter.accept(5).unwrap_err().to_string();
        assert!(lost.contains("2 sample(s) lost"), "{lost}");
        let mut counter = AliveCounter::default();
        counter.accept(1).unwrap();
        assert!(counter
            .accept(1)
            .unwrap_err()
            .to_string()
            .contains("repeats"));
    }
}
