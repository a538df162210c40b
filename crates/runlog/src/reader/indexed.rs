//! The indexed read of [`LogReader::open_channels`](super::LogReader::open_channels): through
//! the summary's chunk indexes, only the parts of the file the wanted channels need are read
//! (the header, the chunks holding their messages, the metadata and attachment records), then
//! walked and checked together (`records::scan_indexed`).

use std::io::{Read, Seek, SeekFrom};

use crate::records::{self, Scan};

/// The indexed read of [`LogReader::open_channels`](super::LogReader::open_channels): the parts
/// of the file read, one after the other, and what they hold. `Ok(None)`: the file cannot be
/// read through its summary.
pub(super) fn read_indexed<R: Read + Seek>(
    file: &mut R,
    len: u64,
    wanted: &dyn Fn(&str) -> bool,
) -> std::io::Result<Option<(Vec<u8>, Scan)>> {
    let Ok(len) = usize::try_from(len) else {
        return Ok(None);
    };
    let magic = records::MAGIC.len();
    if len < magic + records::FOOTER_LEN {
        return Ok(None);
    }
    let mut read = |start: usize, end: usize, out: &mut Vec<u8>| -> std::io::Result<()> {
        file.seek(SeekFrom::Start(start as u64))?;
        let at = out.len();
        out.resize(at + (end - start), 0);
        file.read_exact(&mut out[at..])
    };
    let mut tail = Vec::new();
    read(len - records::FOOTER_LEN, len, &mut tail)?;
    let Some(start) = records::summary_start(&tail, len) else {
        return Ok(None);
    };
    // The data end record, the summary, the footer and the magic.
    tail.clear();
    read(start - 13, len, &mut tail)?;
    let Some(index) = records::index(&tail, start, len) else {
        return Ok(None);
    };
    drop(tail);

    let ids = index.channels(wanted);
    let mut wanted_parts: Vec<(usize, usize)> = index
        .chunks
        .iter()
        .filter(|(_, _, has)| has.is_empty() || has.iter().any(|c| ids.contains(c)))
        .map(|&(offset, length, _)| (offset, length))
        .chain(index.records.iter().copied())
        .collect();
    wanted_parts.sort_unstable();
    // Parts must not overlap (a corrupt index could say so): then they fit in the file.
    if wanted_parts.windows(2).any(|w| w[0].0 + w[0].1 > w[1].0) {
        return Ok(None);
    }
    let total: usize = wanted_parts.iter().map(|p| p.1).sum();
    // Magic and header first: 9 bytes of the header record tell its length.
    let mut bytes = Vec::with_capacity(total + 4096);
    let head = (magic + 9).min(start);
    read(0, head, &mut bytes)?;
    let mut n = [0u8; 8];
    n.copy_from_slice(&bytes[head - 8..head]);
    let Some(head_end) = usize::try_from(u64::from_le_bytes(n))
        .ok()
        .and_then(|n| head.checked_add(n))
        .filter(|&e| e <= start)
    else {
        return Ok(None);
    };
    read(head, head_end, &mut bytes)?;
    let mut pieces = vec![records::Piece {
        file: 0,
        at: 0,
        len: head_end,
    }];
    for (offset, length) in wanted_parts {
        if offset < head_end {
            return Ok(None);
        }
        pieces.push(records::Piece {
            file: offset,
            at: bytes.len(),
            len: length,
        });
        read(offset, offset + length, &mut bytes)?;
    }
    Ok(records::scan_indexed(&bytes, len, &index, &pieces, &ids).map(|scan| (bytes, scan)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::LogReader;
    use crate::recorder::{Recorder, RecorderConfig};
    use crate::{ChunkPolicy, SensorMount};
    use hal::{CornerEvent, CornerKind, MotorCommand, Pose2, SensorFrame};
    use std::io::Cursor;

    fn project(topic: &str) -> bool {
        topic.starts_with("/cornerbot/")
    }

    /// A small log: 2 s of frames, commands, views and a few events, a chunk per 200 ms.
    fn small_log() -> Vec<u8> {
        let config = RecorderConfig {
            sensors: vec![SensorMount {
                name: "front".into(),
                pose: Pose2::new(0.1, 0.0, 0.0),
            }],
            chunk_policy: ChunkPolicy {
                flush_period_ns: 200_000_000,
                ..ChunkPolicy::default()
            },
            ..RecorderConfig::default()
        };
        let mut rec = Recorder::new(Cursor::new(Vec::new()), config).unwrap();
        for i in 0..100u32 {
            let t = u64::from(i) * 20_000_000;
            let frame = SensorFrame {
                seq: i,
                board_time_us: t / 1000,
                ranges: [i as u16; 5],
                encoders: [i as i32, -(i as i32)],
            };
            rec.record_frame(t, &frame).unwrap();
            let wheels = [i as f32 * 0.01, -0.5];
            rec.record_command(t, &MotorCommand { seq: i, wheels })
                .unwrap();
            let pose = Pose2::new(f64::from(i) * 0.01, 0.0, 0.1);
            rec.record_odometry(t, &pose).unwrap();
            rec.record_transforms(t, &pose, None).unwrap();
            rec.record_ranges(t, &[Some(0.3)]).unwrap();
            if i % 30 == 29 {
                let e = CornerEvent {
                    kind: CornerKind::Interior,
                    path_length: 1.0,
                    heading_change: 1.5,
                    time: t as f64 * 1e-9,
                };
                rec.record_corner(t, &e).unwrap();
                rec.record_mapper(t, &serde_json::json!({"vertex": i}))
                    .unwrap();
            }
        }
        rec.finish().unwrap().into_inner()
    }

    type Keys = Vec<(u16, u64, Vec<u8>)>;

    fn keys(log: &LogReader, wanted: impl Fn(&str) -> bool) -> Keys {
        log.messages()
            .filter(|m| wanted(m.topic))
            .map(|m| (m.channel_id, m.log_time_ns, m.data.to_vec()))
            .collect()
    }

    fn indexed(bytes: &[u8]) -> Option<LogReader> {
        let (bytes, scan) =
            read_indexed(&mut Cursor::new(bytes), bytes.len() as u64, &project).unwrap()?;
        Some(LogReader::from_scan("mem.mcap".into(), bytes, scan))
    }

    #[test]
    fn reads_the_project_chunks_only_and_the_same_messages() {
        let bytes = small_log();
        let full = LogReader::from_bytes("mem.mcap", bytes.clone()).unwrap();
        let log = indexed(&bytes).expect("read through the summary");
        assert_eq!(keys(&log, project), keys(&full, project));
        assert_eq!(keys(&log, |t| !project(t)), Vec::new(), "views not read");
        assert!(log.chunk_count() * 2 <= full.chunk_count() + 1);
        assert_eq!(log.metadata(), full.metadata());
        assert_eq!(log.library(), full.library());
        let frames: Vec<_> = log.frames().map(|f| f.unwrap().value).collect();
        assert_eq!(frames.len(), 100);
    }

    #[test]
    fn any_damage_it_reads_makes_it_read_the_file_whole() {
        // Every bit flip is either seen (so `open_channels` falls back to the whole, strict read)
        // or outside what it reads (so what it reads is what was written) — but for the values
        // of metadata records, which MCAP does not checksum (only the data-section CRC covers
        // them, and that needs the whole file).
        let bytes = small_log();
        let full = LogReader::from_bytes("mem.mcap", bytes.clone()).unwrap();
        let want = keys(&full, project);
        let metadata_values: Vec<std::ops::Range<usize>> = full
            .metadata()
            .iter()
            .map(|m| {
                let at = m.offset as usize;
                let mut n = [0u8; 8];
                n.copy_from_slice(&bytes[at + 1..at + 9]);
                // After opcode, length and the name (u32 length + text).
                at + 9 + 4 + m.name.len()..at + 9 + u64::from_le_bytes(n) as usize
            })
            .collect();
        let mut fell_back = 0;
        for i in 0..bytes.len() {
            let mut bad = bytes.clone();
            bad[i] ^= 1 << (i % 8);
            match indexed(&bad) {
                None => fell_back += 1,
                Some(log) => {
                    assert_eq!(keys(&log, project), want, "flip at {i}");
                    if !metadata_values.iter().any(|r| r.contains(&i)) {
                        assert_eq!(log.metadata(), full.metadata(), "flip at {i}");
                    }
                }
            }
        }
        assert!(fell_back > 0);
        // Cut anywhere: no summary to use.
        for k in (0..bytes.len()).step_by(7) {
            assert!(indexed(&bytes[..k]).is_none(), "cut at {k}");
        }
    }
}
