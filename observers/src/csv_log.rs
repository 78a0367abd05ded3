//! The signal log: one CSV row per step, `time [s]` then each selected signal as
//! `component.variable [unit]`. Rows are formatted and written by a thread of their own,
//! off the step path, in batches (one hand-over per [`BATCH_ROWS`] steps, not one per
//! step). A row is only ever written whole: when the file cannot be written (a full disk)
//! the writer cuts it back to its last complete row, the run stops at the next step
//! naming the file, and the summary is still written.
//!
//! A log may keep every N-th step only (`[log] decimate`, `rate_hz`, and the groups'):
//! steps 0, N, 2N, …, so the last step is kept only when N divides the step count. The
//! verdicts never read the log: they see every step as the master makes it.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use master::{ObserverError, StepObserver};
use scenario::Signal;

/// Rows handed to the writer at once.
const BATCH_ROWS: usize = 256;
/// Batches queued between the master and the writer before the master waits.
const QUEUE_BATCHES: usize = 16;

pub struct CsvLog {
    path: PathBuf,
    selected: Vec<(usize, usize)>,
    /// Every `every`-th step is a row (1: every step).
    every: u64,
    /// Rows of the batch being filled, one after the other.
    batch: Vec<f64>,
    batch_rows: usize,
    batches: Option<SyncSender<Vec<f64>>>,
    /// Steps observed, kept as rows or not.
    steps: u64,
    writer: Option<JoinHandle<u64>>,
    failure: Arc<Failure>,
}

/// What a closed log holds.
#[derive(Debug)]
pub struct Closed {
    /// Steps observed whole: with every step kept, the rows.
    pub steps: u64,
    /// Rows in the file.
    pub rows: u64,
    pub error: Option<ObserverError>,
}

/// The writer's first error, for the master to see.
#[derive(Debug, Default)]
struct Failure {
    happened: AtomicBool,
    message: Mutex<Option<ObserverError>>,
}

impl Failure {
    fn set(&self, message: ObserverError) {
        let mut slot = self.message.lock().unwrap_or_else(|e| e.into_inner());
        slot.get_or_insert(message);
        self.happened.store(true, Ordering::Release);
    }

    fn get(&self) -> Option<ObserverError> {
        if !self.happened.load(Ordering::Acquire) {
            return None;
        }
        self.message
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

impl CsvLog {
    /// A log of `signals` at `path` that keeps every `every`-th step (0 is taken as 1).
    pub fn create(path: &Path, signals: &[Signal], every: u64) -> io::Result<Self> {
        let named = |e: io::Error| io::Error::new(e.kind(), format!("{}: {e}", path.display()));
        let mut file = File::create(path).map_err(named)?;
        let mut header = String::from("time [s]");
        for s in signals {
            header.push_str(&format!(",{} [{}]", s.name, s.unit));
        }
        header.push('\n');
        file.write_all(header.as_bytes()).map_err(named)?;
        let width = signals.len() + 1;
        let failure = Arc::new(Failure::default());
        let (sender, receiver) = sync_channel::<Vec<f64>>(QUEUE_BATCHES);
        let (written, log_file) = (header.len() as u64, path.to_path_buf());
        let writer_failure = failure.clone();
        let writer = std::thread::Builder::new()
            .name("csv-log".into())
            .spawn(move || {
                hosting::signals::block_in_this_thread();
                let mut out = RowWriter {
                    file,
                    complete: written,
                    text: String::with_capacity(BATCH_ROWS * width * 20),
                    rows: 0,
                };
                for batch in receiver {
                    if let Err(e) = out.write_batch(&batch, width) {
                        writer_failure.set(ObserverError::Log {
                            file: log_file,
                            reason: e.to_string(),
                        });
                        break;
                    }
                }
                out.rows
            })
            .map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!("cannot start the writer of {}: {e}", path.display()),
                )
            })?;
        Ok(CsvLog {
            path: path.to_path_buf(),
            selected: signals.iter().map(|s| (s.component, s.output)).collect(),
            every: every.max(1),
            batch: Vec::with_capacity(BATCH_ROWS * width),
            batch_rows: 0,
            batches: Some(sender),
            steps: 0,
            writer: Some(writer),
            failure,
        })
    }

    fn send_batch(&mut self) {
        if self.batch_rows == 0 {
            return;
        }
        let width = self.selected.len() + 1;
        let full = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH_ROWS * width));
        self.batch_rows = 0;
        if let Some(batches) = &self.batches {
            // The writer only stops on an I/O error, which `failure` holds. A full queue
            // waits for the writer thread, which runs at normal priority: a master under
            // SCHED_FIFO waits for it at normal priority too, or it could keep the writer
            // from the very CPU it waits for.
            if let Err(std::sync::mpsc::TrySendError::Full(full)) = batches.try_send(full) {
                let _ = hosting::realtime::waiting_at_normal_priority(|| batches.send(full));
            }
        }
    }

    /// Writes what is queued and closes the file: the steps it covers and the rows in it,
    /// and the writer's error if it had one (the rows before it are whole).
    pub fn close(mut self) -> Closed {
        let rows = self.finish();
        let error = self.failure.get();
        // After an error, the steps up to the last whole row.
        let steps = match error {
            None => self.steps,
            Some(_) => rows.saturating_sub(1) * self.every + u64::from(rows > 0),
        };
        Closed { steps, rows, error }
    }

    fn finish(&mut self) -> u64 {
        self.send_batch();
        drop(self.batches.take());
        match self.writer.take() {
            Some(writer) => writer.join().unwrap_or_else(|_| {
                self.failure.set(ObserverError::LogWriterPanicked {
                    file: self.path.clone(),
                });
                0
            }),
            None => 0,
        }
    }
}

impl Drop for CsvLog {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

impl StepObserver for CsvLog {
    fn observe(&mut self, step: u64, time: f64, outputs: &[Vec<f64>]) -> Result<(), ObserverError> {
        if let Some(message) = self.failure.get() {
            return Err(message);
        }
        self.steps += 1;
        if !step.is_multiple_of(self.every) {
            return Ok(());
        }
        self.batch.push(time);
        self.batch
            .extend(self.selected.iter().map(|&(c, o)| outputs[c][o]));
        self.batch_rows += 1;
        if self.batch_rows == BATCH_ROWS {
            self.send_batch();
        }
        Ok(())
    }
}

/// The writer thread's file: rows formatted a batch at a time, written whole.
struct RowWriter {
    file: File,
    /// Bytes of the file that are the header and complete rows.
    complete: u64,
    text: String,
    rows: u64,
}

impl RowWriter {
    fn write_batch(&mut self, batch: &[f64], width: usize) -> io::Result<()> {
        self.text.clear();
        for row in batch.chunks(width) {
            for (i, x) in row.iter().enumerate() {
                if i > 0 {
                    self.text.push(',');
                }
                push_number(&mut self.text, *x);
            }
            self.text.push('\n');
        }
        let text = std::mem::take(&mut self.text);
        let result = self.write_whole(text.as_bytes());
        self.text = text;
        result?;
        self.rows += (batch.len() / width) as u64;
        Ok(())
    }

    fn write_whole(&mut self, bytes: &[u8]) -> io::Result<()> {
        let mut written = 0;
        while written < bytes.len() {
            match self.file.write(&bytes[written..]) {
                Ok(0) => return self.cut_back(bytes, written, io::ErrorKind::WriteZero.into()),
                Ok(n) => written += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return self.cut_back(bytes, written, e),
            }
        }
        self.complete += bytes.len() as u64;
        Ok(())
    }

    /// After a failed write of `bytes`, of which `written` reached the file: keeps the
    /// rows that reached it whole and cuts off the partial one.
    fn cut_back(&mut self, bytes: &[u8], written: usize, error: io::Error) -> io::Result<()> {
        let whole = bytes[..written]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        self.rows += bytes[..whole].iter().filter(|&&b| b == b'\n').count() as u64;
        self.complete += whole as u64;
        let _ = self.file.set_len(self.complete);
        Err(error)
    }
}

/// Shortest text that reads back to the same `f64`; plain notation for ordinary
/// magnitudes, exponent notation for very small or large ones.
pub fn push_number(out: &mut String, x: f64) {
    use std::fmt::Write as _;
    let magnitude = x.abs();
    if x == 0.0 || (1e-5..1e16).contains(&magnitude) || !x.is_finite() {
        let _ = write!(out, "{x}");
    } else {
        let _ = write!(out, "{x:e}");
    }
}

#[cfg(test)]
mod tests {
    use super::push_number;

    #[test]
    fn numbers_read_back_exactly() {
        for x in [
            0.0,
            -0.0,
            0.1,
            1.0 / 3.0,
            1e-7,
            -2.5e-300,
            6.02e23,
            123.456,
            f64::MIN_POSITIVE,
        ] {
            let mut s = String::new();
            push_number(&mut s, x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(s.len() < 26, "{s}");
        }
    }
}
