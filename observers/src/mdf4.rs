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
//!     64  HD     header: links dg_first, fh_first, 0, 0, 0, 0; start time [ns]
//!         FH     file history (mandatory in 4.1): link md_comment; time [ns]
//!         MD     the FH comment (<FHcomment> XML: tool id, vendor, version)
//!         DG     one data group: links dg_next = 0, cg_first, data (the DT), 0; record
//!                id size 0 (a sorted file: one channel group)
//!         CG     one channel group: links cn_first, 0…; cycle count = rows, data bytes
//!                per record = 8 · channels, no invalidation bytes
//!         CN…    one channel per CSV column, linked by cn_next: `time` first as the
//!                master (cn_type 2, sync type 1 = time), then each signal (cn_type 0);
//!                every one an IEEE 754 f64 (data type 4, 64 bits) at byte offset 8 · i,
//!                no conversion (cn_cc_conversion = 0), name and unit as TX blocks
//!         TX…    UTF-8, zero-terminated, padded to 8 bytes: channel names and units
//!         DT     the records, one per CSV row: 8 · channels bytes each, in column order
//! ```
//!
//! A block is `id` (4 bytes, `##XX`), 4 reserved bytes, its length (u64, header
//! included), its link count (u64), the links (u64 file offsets, 0 for none), then its
//! data. The DT block is written last and streamed; its length and the CG's cycle count
//! are written over once the rows are counted.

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

/// Writes `mf4` from the signal log `csv` (header `time [s],component.variable [unit]…`);
/// returns the number of records. Every error names the file and, for a bad cell, its
/// line.
pub fn write_from_csv(csv: &Path, mf4: &Path) -> io::Result<u64> {
    let named =
        |path: &Path, e: io::Error| io::Error::new(e.kind(), format!("{}: {e}", path.display()));
    let mut reader = BufReader::new(File::open(csv).map_err(|e| named(csv, e))?);
    let mut header = String::new();
    reader.read_line(&mut header).map_err(|e| named(csv, e))?;
    let columns: Vec<(String, String)> = header.trim_end().split(',').map(split_header).collect();
    if columns.is_empty() || columns[0].0 != "time" {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{}: the first column is not time", csv.display()),
        ));
    }
    let width = columns.len();
    let start_ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);

    // Lay the blocks out: offsets first, then the bytes.
    let mut blocks: Vec<Vec<u8>> = Vec::new();
    // The HD block right after the ID block, at 64.
    let mut at = 64 + HEADER + 6 * 8 + 32;
    let fh_at = at;
    at += HEADER + 2 * 8 + 16;
    let comment = "<FHcomment><TX>log.csv of a simbench run</TX><tool_id>simbench</tool_id>\
                   <tool_vendor>simbench</tool_vendor><tool_version>0.1.0</tool_version></FHcomment>";
    let md = text_block(b"##MD", comment);
    let md_at = at;
    at += md.len() as u64;
    let dg_at = at;
    at += HEADER + 4 * 8 + 8;
    let cg_at = at;
    at += HEADER + 6 * 8 + 32;
    // Channels, each followed by its name and unit.
    let mut channels: Vec<Vec<u8>> = Vec::new();
    let mut channel_at = Vec::with_capacity(width);
    let mut texts: Vec<(Vec<u8>, Vec<u8>)> = Vec::new();
    for (name, unit) in &columns {
        let name = text_block(b"##TX", name);
        let unit = text_block(b"##TX", unit);
        channel_at.push(at);
        at += HEADER + 8 * 8 + 72 + name.len() as u64 + unit.len() as u64;
        texts.push((name, unit));
    }
    let dt_at = at;
    for (i, (name, unit)) in texts.iter().enumerate() {
        let next = channel_at.get(i + 1).copied().unwrap_or(0);
        let name_at = channel_at[i] + HEADER + 8 * 8 + 72;
        let unit_at = name_at + name.len() as u64;
        let mut bytes = channel_block(next, name_at, unit_at, i == 0, 8 * i as u32);
        bytes.extend_from_slice(name);
        bytes.extend_from_slice(unit);
        channels.push(bytes);
    }
    let mut hd = Vec::with_capacity(32);
    hd.extend_from_slice(&start_ns.to_le_bytes());
    hd.extend_from_slice(&0i16.to_le_bytes());
    hd.extend_from_slice(&0i16.to_le_bytes());
    hd.extend_from_slice(&[0, 0, 0, 0]); // time flags (UTC), class, flags, reserved
    hd.extend_from_slice(&[0; 16]); // start angle, start distance
    blocks.push(id_block());
    blocks.push(block(b"##HD", &[dg_at, fh_at, 0, 0, 0, 0], &hd));
    let mut fh = Vec::with_capacity(16);
    fh.extend_from_slice(&start_ns.to_le_bytes());
    fh.extend_from_slice(&[0; 8]); // time zone, DST, flags, reserved
    blocks.push(block(b"##FH", &[0, md_at], &fh));
    blocks.push(md);
    blocks.push(block(b"##DG", &[0, cg_at, dt_at, 0], &[0; 8]));
    let record_bytes = 8 * width as u32;
    let cg_data = |cycles: u64| {
        let mut d = Vec::with_capacity(32);
        d.extend_from_slice(&0u64.to_le_bytes()); // record id
        d.extend_from_slice(&cycles.to_le_bytes());
        d.extend_from_slice(&0u16.to_le_bytes()); // flags
        d.extend_from_slice(&0u16.to_le_bytes()); // path separator
        d.extend_from_slice(&[0; 4]);
        d.extend_from_slice(&record_bytes.to_le_bytes());
        d.extend_from_slice(&0u32.to_le_bytes()); // invalidation bytes
        d
    };
    let first_cn = channel_at[0];
    blocks.push(block(b"##CG", &[0, first_cn, 0, 0, 0, 0], &cg_data(0)));
    blocks.extend(channels);

    let file = File::create(mf4).map_err(|e| named(mf4, e))?;
    let mut out = BufWriter::with_capacity(1 << 16, file);
    let mut written = 0u64;
    for b in &blocks {
        out.write_all(b).map_err(|e| named(mf4, e))?;
        written += b.len() as u64;
    }
    debug_assert_eq!(written, dt_at);
    // The DT block: its header now, its length once the rows are counted.
    out.write_all(&block(b"##DT", &[], &[]))
        .map_err(|e| named(mf4, e))?;
    let mut rows = 0u64;
    let mut line = String::new();
    let mut record = Vec::with_capacity(record_bytes as usize);
    loop {
        line.clear();
        if reader.read_line(&mut line).map_err(|e| named(csv, e))? == 0 {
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
        out.write_all(&record).map_err(|e| named(mf4, e))?;
        rows += 1;
    }
    let mut file = out.into_inner().map_err(|e| named(mf4, e.into_error()))?;
    // DT length (header + records), then the CG's cycle count.
    let dt_length = HEADER + rows * u64::from(record_bytes);
    file.seek(SeekFrom::Start(dt_at + 8))
        .and_then(|_| file.write_all(&dt_length.to_le_bytes()))
        .and_then(|_| file.seek(SeekFrom::Start(cg_at + HEADER + 6 * 8 + 8)))
        .and_then(|_| file.write_all(&rows.to_le_bytes()))
        .and_then(|_| file.sync_all())
        .map_err(|e| named(mf4, e))?;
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
        assert_eq!(write_from_csv(&csv, &mf4).unwrap(), 2);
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
