//! `log.mf4`: the signal log as an ASAM MDF 4.10 file, for CANape, INCA and asammdf.
//!
//! Written from `log.csv` once the run has ended (`[log] format = ["csv", "mf4"]`), row by
//! row, so memory stays bounded however long the log; the CSV is read, never changed. The
//! CSV holds each value as the shortest text that reads back to the same `f64`, so the
//! file's values are bit for bit the logged ones.
//!
//! The subset of MDF 4 written, all little-endian, every block 8-byte aligned:
//!
//! ```text
//! offset  block  what
//!      0  ID     64 bytes: "MDF     ", "4.10    ", program "simbench", version 410
//!     64  HD     header: links dg_first, fh_first, 0, 0, 0, md_comment; the run's start
//!                time [ns]
//!         FH     file history (mandatory in 4.1): link md_comment; time [ns]
//!         MD     the FH comment (<FHcomment> XML: tool id, vendor, version)
//!         MD     the HD comment (<HDcomment>: <TX>, then <common_properties> with the
//!                scenario, config_hash, bench_version, commit)
//!         DG…    one data group per log (the main log first, then each [log.groups.NAME]),
//!                linked by dg_next: links dg_next, cg_first, data (its DT), 0; record id
//!                size 0 (each DG one channel group: a sorted file)
//!         CG     its channel group: links cn_first, acquisition name (TX: the log's
//!                file name)…; cycle count = rows, data bytes per record = 8 · channels,
//!                no invalidation bytes
//!         CN…    one channel per CSV column, linked by cn_next: `time` first as the
//!                master (cn_type 2, sync type 1 = time; every DG has its own, as a
//!                raster of its own), then each signal (cn_type 0); every one an IEEE 754
//!                f64 (data type 4, 64 bits) at byte offset 8 · i; name, unit and
//!                comment (the variable's description) as TX blocks
//!         CC     an enumerated signal's conversion: cc_type 7 (value to text), one
//!                value (f64) and TX per label, default link 0 (no text)
//!         DT…    each log's records, one per CSV row: 8 · channels bytes each, in
//!                column order, after all the blocks above
//! ```
//!
//! A block is `id` (4 bytes, `##XX`), 4 reserved bytes, its length (u64, header
//! included), its link count (u64), the links (u64 file offsets, 0 for none), then its
//! data. The DT blocks are written last and streamed one after the other; each one's
//! length, its DG's data link and its CG's cycle count are written over once its rows are
//! counted.

use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Seek, SeekFrom, Write};
use std::path::Path;

/// The MDF version written.
pub const VERSION: u16 = 410;

const HEADER: u64 = 24;

fn padded(n: u64) -> u64 {
    n.div_ceil(8) * 8
}

/// A block's bytes: header, links, data (padded to 8 bytes).
fn block(id: &[u8; 4], links: &[u64], data: &[u8]) -> Vec<u8> {
    let length = HEADER + 8 * links.len() as u64 + padded(data.len() as u64);
    let mut out = Vec::with_capacity(length as usize);
    out.extend_from_slice(b"##");
    out.extend_from_slice(&id[2..]);
    out.extend_from_slice(&[0; 4]);
    out.extend_from_slice(&length.to_le_bytes());
    out.extend_from_slice(&(links.len() as u64).to_le_bytes());
    for l in links {
        out.extend_from_slice(&l.to_le_bytes());
    }
    out.extend_from_slice(data);
    out.resize(length as usize, 0);
    out
}

fn text_block(id: &[u8; 4], text: &str) -> Vec<u8> {
    let mut data = text.as_bytes().to_vec();
    data.push(0);
    block(id, &[], &data)
}

fn id_block() -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(b"MDF     ");
    out.extend_from_slice(b"4.10    ");
    out.extend_from_slice(b"simbench");
    out.extend_from_slice(&[0; 4]);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&[0; 30]);
    out.extend_from_slice(&0u16.to_le_bytes()); // unfinalized flags: none, finalized
    out.extend_from_slice(&0u16.to_le_bytes());
    out
}

/// A channel block: `master` for the time channel; the data at `byte_offset`.
fn channel_block(next: u64, name: u64, unit: u64, master: bool, byte_offset: u32) -> Vec<u8> {
    let mut data = Vec::with_capacity(72);
    data.push(if master { 2 } else { 0 }); // cn_type: master / fixed-length data
    data.push(if master { 1 } else { 0 }); // cn_sync_type: time / none
    data.push(4); // cn_data_type: IEEE 754 float, little-endian
    data.push(0); // cn_bit_offset
    data.extend_from_slice(&byte_offset.to_le_bytes());
    data.extend_from_slice(&64u32.to_le_bytes()); // cn_bit_count
    data.extend_from_slice(&0u32.to_le_bytes()); // cn_flags
    data.extend_from_slice(&0u32.to_le_bytes()); // cn_inval_bit_pos
    data.push(0); // cn_precision
    data.push(0); // reserved
    data.extend_from_slice(&0u16.to_le_bytes()); // cn_attachment_count
    data.extend_from_slice(&[0; 48]); // value range and limits: none (flags say so)
                                      // Links: next, composition, name, source, conversion, data, unit, comment.
    block(b"##CN", &[next, 0, name, 0, 0, 0, unit, 0], &data)
}

/// A CSV header cell `name [unit]` as (name, unit).
fn split_header(cell: &str) -> (String, String) {
    let cell = cell.trim();
    match cell.rsplit_once(" [") {
        Some((name, unit)) if unit.ends_with(']') => (
            name.trim().to_string(),
            unit.trim_end_matches(']').to_string(),
        ),
        _ => (cell.to_string(), String::new()),
    }
}

/// What the MDF 4 header says about the run (the HD comment's common properties).
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    pub scenario: String,
    /// As summary.json's `config_hash`.
    pub config_hash: String,
    pub bench_version: String,
    pub commit: String,
    /// The run's start, ns since the Unix epoch (UTC).
    pub start_ns: u64,
}

/// One signal column of a log, beyond its CSV header's name and unit.
#[derive(Debug, Clone, Default)]
pub struct Column {
    /// The channel comment.
    pub description: String,
    /// What its integer values mean: a value-to-text conversion when not empty.
    pub labels: Vec<(i64, String)>,
}

/// One log to write as a data group: its CSV, and its signal columns (all but `time`).
#[derive(Debug, Clone)]
pub struct Log<'a> {
    pub csv: &'a Path,
    pub columns: &'a [Column],
}

/// Text safe inside XML elements.
fn xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The blocks before the data, laid out one after the other; links are set once the
/// blocks they point at have their places.
struct Blocks {
    bytes: Vec<u8>,
}

impl Blocks {
    /// Appends a block; returns its offset in the file.
    fn push(&mut self, bytes: Vec<u8>) -> u64 {
        let at = self.bytes.len() as u64;
        self.bytes.extend_from_slice(&bytes);
        at
    }

    fn text(&mut self, text: &str) -> u64 {
        self.push(text_block(b"##TX", text))
    }

    fn link(&mut self, block_at: u64, index: usize, to: u64) {
        let at = (block_at + HEADER) as usize + 8 * index;
        self.bytes[at..at + 8].copy_from_slice(&to.to_le_bytes());
    }

    fn set_u64(&mut self, at: u64, value: u64) {
        let at = at as usize;
        self.bytes[at..at + 8].copy_from_slice(&value.to_le_bytes());
    }
}

/// A value-to-text conversion block (cc_type 7) of `labels`, its text links 0 for now:
/// the texts follow it, linked by [`write`].
fn value_to_text_block(labels: &[(i64, String)]) -> Vec<u8> {
    let n = labels.len();
    let mut data = Vec::with_capacity(24 + 8 * n);
    data.push(7); // cc_type: value to text
    data.push(0); // cc_precision
    data.extend_from_slice(&0u16.to_le_bytes()); // cc_flags
    data.extend_from_slice(&(n as u16 + 1).to_le_bytes()); // cc_ref_count: texts + default
    data.extend_from_slice(&(n as u16).to_le_bytes()); // cc_val_count
    data.extend_from_slice(&[0; 16]); // physical range: none (flags say so)
    for (value, _) in labels {
        data.extend_from_slice(&(*value as f64).to_le_bytes());
    }
    // Links: name, unit, comment, inverse, then a text per value and the default.
    block(b"##CC", &vec![0; 4 + n + 1], &data)
}

/// A CSV header (`time [s],component.variable [unit]…`) as (name, unit) pairs.
fn read_header(csv: &Path, reader: &mut impl BufRead) -> io::Result<Vec<(String, String)>> {
    let mut header = String::new();
    reader
        .read_line(&mut header)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", csv.display())))?;
    let columns: Vec<(String, String)> = header.trim_end().split(',').map(split_header).collect();
    if columns.is_empty() || columns[0].0 != "time" {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{}: the first column is not time", csv.display()),
        ));
    }
    Ok(columns)
}

/// Writes `mf4` from the logs (each a CSV with header `time [s],component.variable
/// [unit]…`), one data group each, in order; returns each one's number of records.
/// Every error names the file and, for a bad cell, its line.
pub fn write(mf4: &Path, run: &RunInfo, logs: &[Log]) -> io::Result<Vec<u64>> {
    let named =
        |path: &Path, e: io::Error| io::Error::new(e.kind(), format!("{}: {e}", path.display()));
    let mut readers = Vec::with_capacity(logs.len());
    let mut headers = Vec::with_capacity(logs.len());
    for log in logs {
        let mut reader = BufReader::new(File::open(log.csv).map_err(|e| named(log.csv, e))?);
        let columns = read_header(log.csv, &mut reader)?;
        if columns.len() != log.columns.len() + 1 {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "{}: {} columns, {} signals and time expected",
                    log.csv.display(),
                    columns.len(),
                    log.columns.len()
                ),
            ));
        }
        readers.push(reader);
        headers.push(columns);
    }

    let mut b = Blocks { bytes: id_block() };
    let mut hd = Vec::with_capacity(32);
    hd.extend_from_slice(&run.start_ns.to_le_bytes());
    hd.extend_from_slice(&0i16.to_le_bytes());
    hd.extend_from_slice(&0i16.to_le_bytes());
    hd.extend_from_slice(&[0, 0, 0, 0]); // time flags (UTC), class, flags, reserved
    hd.extend_from_slice(&[0; 16]); // start angle, start distance
    let hd_at = b.push(block(b"##HD", &[0; 6], &hd));
    let mut fh = Vec::with_capacity(16);
    fh.extend_from_slice(&run.start_ns.to_le_bytes());
    fh.extend_from_slice(&[0; 8]); // time zone, DST, flags, reserved
    let fh_at = b.push(block(b"##FH", &[0, 0], &fh));
    let fh_comment = format!(
        "<FHcomment><TX>log.csv of a simbench run</TX><tool_id>simbench</tool_id>\
         <tool_vendor>simbench</tool_vendor><tool_version>{}</tool_version></FHcomment>",
        xml(&run.bench_version)
    );
    let fh_md = b.push(text_block(b"##MD", &fh_comment));
    b.link(fh_at, 1, fh_md);
    let property =
        |name: &str, value: &str| format!("<e name=\"{name}\" type=\"string\">{}</e>", xml(value));
    let hd_comment = format!(
        "<HDcomment><TX>simbench run of scenario {}</TX><common_properties>{}{}{}{}</common_properties></HDcomment>",
        xml(&run.scenario),
        property("scenario", &run.scenario),
        property("config_hash", &run.config_hash),
        property("bench_version", &run.bench_version),
        property("commit", &run.commit),
    );
    let hd_md = b.push(text_block(b"##MD", &hd_comment));
    b.link(hd_at, 1, fh_at);
    b.link(hd_at, 5, hd_md);

    // Per log: its DG and CG (to fill in once its rows are counted) and record size.
    let mut groups: Vec<(u64, u64, u32)> = Vec::with_capacity(logs.len());
    let mut previous_dg = None;
    for (log, columns) in logs.iter().zip(&headers) {
        let dg_at = b.push(block(b"##DG", &[0; 4], &[0; 8]));
        match previous_dg {
            None => b.link(hd_at, 0, dg_at),
            Some(previous) => b.link(previous, 0, dg_at),
        }
        previous_dg = Some(dg_at);
        let record_bytes = 8 * columns.len() as u32;
        let mut cg = Vec::with_capacity(32);
        cg.extend_from_slice(&0u64.to_le_bytes()); // record id
        cg.extend_from_slice(&0u64.to_le_bytes()); // cycle count, once counted
        cg.extend_from_slice(&0u16.to_le_bytes()); // flags
        cg.extend_from_slice(&0u16.to_le_bytes()); // path separator
        cg.extend_from_slice(&[0; 4]);
        cg.extend_from_slice(&record_bytes.to_le_bytes());
        cg.extend_from_slice(&0u32.to_le_bytes()); // invalidation bytes
        let cg_at = b.push(block(b"##CG", &[0; 6], &cg));
        b.link(dg_at, 1, cg_at);
        let file_name = log
            .csv
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let acquisition = b.text(&file_name);
        b.link(cg_at, 2, acquisition);
        let mut previous_cn = None;
        for (i, (name, unit)) in columns.iter().enumerate() {
            let cn_at = b.push(channel_block(0, 0, 0, i == 0, 8 * i as u32));
            match previous_cn {
                None => b.link(cg_at, 1, cn_at),
                Some(previous) => b.link(previous, 0, cn_at),
            }
            previous_cn = Some(cn_at);
            let name_at = b.text(name);
            b.link(cn_at, 2, name_at);
            let unit_at = b.text(unit);
            b.link(cn_at, 6, unit_at);
            let Some(column) = i.checked_sub(1).map(|k| &log.columns[k]) else {
                continue;
            };
            if !column.description.is_empty() {
                let comment = b.text(&column.description);
                b.link(cn_at, 7, comment);
            }
            if !column.labels.is_empty() {
                let cc_at = b.push(value_to_text_block(&column.labels));
                b.link(cn_at, 4, cc_at);
                for (k, (_, label)) in column.labels.iter().enumerate() {
                    let text = b.text(label);
                    b.link(cc_at, 4 + k, text);
                }
            }
        }
        groups.push((dg_at, cg_at, record_bytes));
    }

    // The DTs follow, one after the other; each one's place and length go into the
    // blocks above once it is written, and those are written over at the end.
    let file = File::create(mf4).map_err(|e| named(mf4, e))?;
    let mut out = BufWriter::with_capacity(1 << 16, file);
    out.write_all(&b.bytes).map_err(|e| named(mf4, e))?;
    let mut at = b.bytes.len() as u64;
    let mut counts = Vec::with_capacity(logs.len());
    for ((log, reader), &(dg_at, cg_at, record_bytes)) in logs.iter().zip(&mut readers).zip(&groups)
    {
        let dt_at = at;
        out.write_all(&block(b"##DT", &[], &[]))
            .map_err(|e| named(mf4, e))?;
        let rows = stream_records(log.csv, reader, record_bytes, &mut out).map_err(|e| match e
            .kind()
        {
            io::ErrorKind::InvalidData => e,
            _ => named(mf4, e),
        })?;
        let dt_length = HEADER + rows * u64::from(record_bytes);
        at = dt_at + dt_length;
        b.link(dg_at, 2, dt_at);
        b.set_u64(cg_at + HEADER + 6 * 8 + 8, rows);
        counts.push((dt_at, dt_length, rows));
    }
    let mut file = out.into_inner().map_err(|e| named(mf4, e.into_error()))?;
    let mut rows = Vec::with_capacity(counts.len());
    for (dt_at, dt_length, count) in counts {
        file.seek(SeekFrom::Start(dt_at + 8))
            .and_then(|_| file.write_all(&dt_length.to_le_bytes()))
            .map_err(|e| named(mf4, e))?;
        rows.push(count);
    }
    file.seek(SeekFrom::Start(0))
        .and_then(|_| file.write_all(&b.bytes))
        .and_then(|_| file.sync_all())
        .map_err(|e| named(mf4, e))?;
    Ok(rows)
}

/// Streams the CSV rows after the header into `out` as records of `record_bytes`;
/// returns the number of rows.
fn stream_records(
    csv: &Path,
    reader: &mut impl BufRead,
    record_bytes: u32,
    out: &mut impl Write,
) -> io::Result<u64> {
    let width = record_bytes as usize / 8;
    let mut rows = 0u64;
    let mut line = String::new();
    let mut record = Vec::with_capacity(record_bytes as usize);
    loop {
        line.clear();
        let read = reader
            .read_line(&mut line)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", csv.display())))?;
        if read == 0 {
            break;
        }
        let text = line.trim_end_matches(['\n', '\r']);
        if text.is_empty() {
            continue;
        }
        record.clear();
        for (k, cell) in text.split(',').enumerate() {
            let value: f64 = cell.trim().parse().map_err(|_| {
                io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!(
                        "{}:{}: column {}: '{cell}' is not a number",
                        csv.display(),
                        rows + 2,
                        k + 1
                    ),
                )
            })?;
            record.extend_from_slice(&value.to_le_bytes());
        }
        if record.len() != record_bytes as usize {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "{}:{}: {} cells, the header has {width}",
                    csv.display(),
                    rows + 2,
                    record.len() / 8
                ),
            ));
        }
        out.write_all(&record)?;
        rows += 1;
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn u64_at(b: &[u8], at: usize) -> u64 {
        u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
    }

    #[test]
    fn the_blocks_link_up_and_hold_the_values() {
        let dir = std::env::temp_dir().join(format!("mdf4-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("log.csv");
        std::fs::write(
            &csv,
            "time [s],plant.beta [rad],plant.mode [1]\n0,0.1,1\n0.001,-2.5e-300,NaN\n",
        )
        .unwrap();
        let mf4 = dir.join("log.mf4");
        let columns = [Column::default(), Column::default()];
        let logs = [Log {
            csv: &csv,
            columns: &columns,
        }];
        assert_eq!(write(&mf4, &RunInfo::default(), &logs).unwrap(), [2]);
        let b = std::fs::read(&mf4).unwrap();
        assert_eq!(&b[..8], b"MDF     ");
        assert_eq!(u16::from_le_bytes([b[28], b[29]]), 410);
        assert_eq!(&b[64..68], b"##HD");
        let dg = u64_at(&b, 64 + 24) as usize;
        assert_eq!(&b[dg..dg + 4], b"##DG");
        let cg = u64_at(&b, dg + 24 + 8) as usize;
        let dt = u64_at(&b, dg + 24 + 16) as usize;
        assert_eq!(&b[cg..cg + 4], b"##CG");
        assert_eq!(u64_at(&b, cg + 24 + 48 + 8), 2, "cycle count");
        assert_eq!(&b[dt..dt + 4], b"##DT");
        assert_eq!(u64_at(&b, dt + 8), 24 + 2 * 24, "DT length");
        assert_eq!(b.len(), dt + 24 + 48);
        let value = |row: usize, col: usize| {
            f64::from_le_bytes(b[dt + 24 + row * 24 + col * 8..][..8].try_into().unwrap())
        };
        assert_eq!(value(0, 1), 0.1);
        assert_eq!(value(1, 1), -2.5e-300);
        assert!(value(1, 2).is_nan());
        // Three channels, time first as the master.
        let mut cn = u64_at(&b, cg + 24 + 8) as usize;
        let mut names = Vec::new();
        while cn != 0 {
            assert_eq!(&b[cn..cn + 4], b"##CN");
            let name = u64_at(&b, cn + 24 + 16) as usize;
            let end = b[name + 24..].iter().position(|&c| c == 0).unwrap();
            names.push(String::from_utf8(b[name + 24..name + 24 + end].to_vec()).unwrap());
            cn = u64_at(&b, cn + 24) as usize;
        }
        assert_eq!(names, ["time", "plant.beta", "plant.mode"]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
