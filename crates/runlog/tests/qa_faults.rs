//! Logs under faults, at the library level: valid MCAP from other writers (channels only in the
//! summary, statistics anywhere in it, compressed chunks) and `recover` never writing over a file.

use std::path::PathBuf;

use cornerbot_runlog::{recover, summarize, LogReader, Problem};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

fn record(out: &mut Vec<u8>, opcode: u8, body: &[u8]) {
    out.push(opcode);
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(body);
}

fn string(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

fn header() -> Vec<u8> {
    let mut b = Vec::new();
    string(&mut b, "");
    string(&mut b, "hand-made");
    b
}

fn schema() -> Vec<u8> {
    let mut b = 1u16.to_le_bytes().to_vec();
    string(&mut b, "foo.Bar");
    string(&mut b, "jsonschema");
    string(&mut b, "{}");
    b
}

fn channel() -> Vec<u8> {
    let mut b = [1u16.to_le_bytes(), 1u16.to_le_bytes()].concat();
    string(&mut b, "/foo");
    string(&mut b, "json");
    b.extend_from_slice(&0u32.to_le_bytes()); // no channel metadata
    b
}

/// One schema, one channel, no message.
fn statistics() -> Vec<u8> {
    let mut b = 0u64.to_le_bytes().to_vec();
    b.extend_from_slice(&1u16.to_le_bytes());
    for n in [1u32, 0, 0, 0] {
        b.extend_from_slice(&n.to_le_bytes());
    }
    b.extend_from_slice(&[0; 16]);
    b.extend_from_slice(&0u32.to_le_bytes());
    b
}

/// A file of no message whose schema and channel are only in the summary, as the Python `mcap`
/// writer leaves one; `stats_first` puts the statistics before the definitions.
fn summary_only(stats_first: bool) -> Vec<u8> {
    let mut f = MAGIC.to_vec();
    record(&mut f, 0x01, &header());
    record(&mut f, 0x0F, &0u32.to_le_bytes());
    let summary_start = f.len() as u64;
    if stats_first {
        record(&mut f, 0x0B, &statistics());
    }
    record(&mut f, 0x03, &schema());
    record(&mut f, 0x04, &channel());
    if !stats_first {
        record(&mut f, 0x0B, &statistics());
    }
    let footer = [
        summary_start.to_le_bytes().as_slice(),
        &0u64.to_le_bytes(),
        &0u32.to_le_bytes(),
    ]
    .concat();
    record(&mut f, 0x02, &footer);
    f.extend_from_slice(MAGIC);
    f
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("qa_faults");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn channels_only_in_the_summary_count_in_its_statistics() {
    for stats_first in [false, true] {
        let log = LogReader::from_bytes("summary-only.mcap", summary_only(stats_first))
            .unwrap_or_else(|e| panic!("stats first {stats_first}: {e}"));
        let channels = log.channels();
        assert_eq!(channels.len(), 1);
        assert_eq!(channels[0].topic, "/foo");
        assert_eq!(channels[0].schema_name, "foo.Bar");
        assert_eq!(channels[0].message_count, 0);
    }
    // The statistics are still checked: one channel too many is damage.
    let mut bad = summary_only(false);
    let stats = statistics();
    let pos = bad.windows(stats.len()).position(|w| w == stats).unwrap();
    bad[pos + 8 + 2] = 2; // channel_count 2
    let e = LogReader::from_bytes("bad.mcap", bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("says 2 channels"), "{e}");
}

#[test]
fn an_unknown_compression_is_unsupported_not_damage_to_recover() {
    let mut f = MAGIC.to_vec();
    record(&mut f, 0x01, &header());
    let chunk_at = f.len() as u64;
    let mut chunk = Vec::new();
    for n in [0u64, 0, 100] {
        chunk.extend_from_slice(&n.to_le_bytes());
    }
    chunk.extend_from_slice(&0u32.to_le_bytes());
    // `zstd` and `lz4` are read (tests/compressed.rs); other compressions are not.
    string(&mut chunk, "bz2");
    chunk.extend_from_slice(&4u64.to_le_bytes());
    chunk.extend_from_slice(b"BZh9");
    record(&mut f, 0x06, &chunk);
    let path = tmp("bz2.mcap");
    std::fs::write(&path, &f).unwrap();
    let summary = summarize(&path).unwrap();
    let damage = summary.damage.as_ref().unwrap();
    assert_eq!(damage.offset, chunk_at);
    assert!(matches!(damage.problem, Problem::Unsupported(_)));
    let text = summary.to_string();
    assert!(text.contains("UNREADABLE from byte"), "{text}");
    assert!(!text.contains("cornerbot recover"), "{text}");
}

/// A finished log (the `mcap` crate's writer) of `messages` messages `{"i":N}` on one channel,
/// in chunks of about `chunk_size` bytes (`None`: the writer's default).
fn foo_log(messages: u32, chunk_size: Option<u64>) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .chunk_size(chunk_size)
        .create(std::io::Cursor::new(Vec::new()))
        .unwrap();
    let schema = w.add_schema("foo.Bar", "jsonschema", b"{}").unwrap();
    let channel = w
        .add_channel(schema, "/foo", "json", &Default::default())
        .unwrap();
    for i in 0..messages {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: i,
            log_time: u64::from(i) * 1000,
            publish_time: u64::from(i) * 1000,
        };
        w.write_to_known_channel(&header, format!("{{\"i\":{i}}}").as_bytes())
            .unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

#[test]
fn recover_writes_over_no_file_beside_its_output() {
    // `recover X.recovering -o X`: the temporary file of old was the input itself.
    let output = tmp("beside.mcap");
    let input = tmp("beside.mcap.recovering");
    let dir = output.parent().unwrap().to_owned();
    let temporaries = || -> Vec<PathBuf> {
        std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("beside.mcap.recovering-"))
            })
            .collect()
    };
    // What an earlier run of this test left.
    for p in temporaries() {
        std::fs::remove_file(p).unwrap();
    }
    let _ = std::fs::remove_file(&output);
    let bytes = foo_log(3, None);
    let cut = &bytes[..bytes.len() - 100];
    std::fs::write(&input, cut).unwrap();
    let report = recover(&input, &output).unwrap();
    assert_eq!(report.messages_recovered, 3);
    assert_eq!(std::fs::read(&input).unwrap(), cut, "the input was changed");
    assert!(LogReader::open(&output).is_ok());

    // Nor anyone's file named like a temporary one.
    let stray = tmp(&format!("beside.mcap.recovering-{}-0", std::process::id()));
    std::fs::write(&stray, "keep me\n").unwrap();
    recover(&input, &output).unwrap();
    assert_eq!(std::fs::read_to_string(&stray).unwrap(), "keep me\n");
    assert_eq!(
        temporaries(),
        std::slice::from_ref(&stray),
        "temporary files left"
    );
    std::fs::remove_file(&stray).unwrap();
}

#[test]
fn recover_keeps_the_whole_chunks_after_a_damaged_one() {
    // A finished log of many small chunks.
    let bytes = foo_log(100, Some(200));
    let whole = LogReader::from_bytes("whole.mcap", bytes.clone()).unwrap();
    assert!(whole.chunk_count() > 5);

    // A flipped bit inside the third chunk's messages, and a huge length field in the fifth
    // chunk's record header: each costs its own chunk only.
    let mut chunks = Vec::new(); // (offset, end) of each chunk record
    let mut pos = MAGIC.len();
    while bytes[pos] != 0x0F {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        if bytes[pos] == 0x06 {
            chunks.push((pos, pos + 9 + len));
        }
        pos += 9 + len;
    }
    let in_chunk = |k: usize| {
        whole
            .messages()
            .filter(|m| (chunks[k].0..chunks[k].1).contains(&(m.offset as usize)))
            .count() as u64
    };
    let lost = in_chunk(2) + in_chunk(4);
    assert!(in_chunk(2) > 0 && in_chunk(4) > 0);
    let mut bad = bytes.clone();
    bad[chunks[2].1 - 3] ^= 0x04;
    bad[chunks[4].0 + 1..chunks[4].0 + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let partial = LogReader::from_bytes_partial("bad.mcap", bad.clone()).unwrap();
    let damage = match partial.error {
        Some(cornerbot_runlog::ReadError::Damaged { damage, .. }) => damage,
        other => panic!("{other:?}"),
    };
    assert_eq!(damage.offset, chunks[2].0 as u64);
    let (out, report) = cornerbot_runlog::recover::recover_bytes(&bad).unwrap();
    let fixed = LogReader::from_bytes("fixed.mcap", out).unwrap();
    assert_eq!(report.messages_recovered, whole.message_count() - lost);
    assert_eq!(report.chunks_recovered, whole.chunk_count() - 2);
    assert_eq!(fixed.message_count(), report.messages_recovered);
    assert_eq!(report.damage, Some(damage));
    assert!(
        report.bytes_lost > 0 && report.bytes_lost < 1000,
        "{report:?}"
    );
    let last = fixed.messages().last().unwrap();
    assert_eq!(last.data, b"{\"i\":99}");
}

#[test]
fn an_empty_file_is_named_as_empty() {
    let path = tmp("empty.mcap");
    std::fs::write(&path, b"").unwrap();
    let err = LogReader::open(&path).unwrap_err().to_string();
    assert!(err.contains("the file is empty"), "{err}");
    let err = LogReader::open_partial(&path).err().unwrap().to_string();
    assert!(err.contains("the file is empty"), "{err}");
    let err = recover(&path, tmp("empty-recovered.mcap")).unwrap_err();
    assert!(err.to_string().contains("the file is empty"), "{err}");
    assert!(!tmp("empty-recovered.mcap").exists());
    // A cut magic is still a truncation.
    std::fs::write(&path, b"\x89MC").unwrap();
    let err = LogReader::open(&path).unwrap_err().to_string();
    assert!(err.contains("leading magic"), "{err}");
}
