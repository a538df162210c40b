//! A systematic damage campaign on recorder logs: every record of a small synthetic log (the
//! header, each kind of data-section record, each summary record, the footer and the end magic)
//! damaged in several ways — a flipped bit in its opcode, its length field, each of its first
//! bytes and its payload; the file cut inside it and just after it; the record duplicated;
//! garbage inserted before it — and, for each damaged file, every reader run: no panic, an error
//! offset at the damaged record, `recover` keeping everything outside it (read back by our reader
//! and by the `mcap` crate's), and `inspect`'s "would keep" equal to what `recover` keeps. Then a
//! seeded random campaign (proptest) of the invariants that hold for any damage.

mod common;

use std::collections::BTreeSet;
use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use common::synthetic;
use cornerbot_runlog::recover::{recover_bytes, recoverable, RecoverError};
use cornerbot_runlog::{summarize, ChunkStream, LogReader};

const MAGIC_LEN: usize = 8;

mod op {
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE: u8 = 0x05;
    pub const ATTACHMENT: u8 = 0x09;
    pub const METADATA: u8 = 0x0C;
}

/// A top-level record of the intact file (`op` 0xFF: the end magic).
#[derive(Clone, Debug)]
struct Rec {
    op: u8,
    at: usize,
    end: usize,
}

impl Rec {
    fn body(&self) -> Range<usize> {
        self.at + 9..self.end
    }
}

fn name(op: u8) -> &'static str {
    match op {
        0x01 => "header",
        0x02 => "footer",
        0x03 => "schema",
        0x04 => "channel",
        0x05 => "message",
        0x06 => "chunk",
        0x07 => "message index",
        0x08 => "chunk index",
        0x09 => "attachment",
        0x0A => "attachment index",
        0x0B => "statistics",
        0x0C => "metadata",
        0x0D => "metadata index",
        0x0E => "summary offset",
        0x0F => "data end",
        0xFF => "end magic",
        _ => "?",
    }
}

fn u64_at(b: &[u8], p: usize) -> u64 {
    u64::from_le_bytes(b[p..p + 8].try_into().unwrap())
}

/// The top-level records of an intact file, then the end magic.
fn records(b: &[u8]) -> Vec<Rec> {
    let mut out = Vec::new();
    let mut p = MAGIC_LEN;
    let end = b.len() - MAGIC_LEN;
    while p < end {
        let e = p + 9 + u64_at(b, p + 1) as usize;
        out.push(Rec {
            op: b[p],
            at: p,
            end: e,
        });
        p = e;
    }
    out.push(Rec {
        op: 0xFF,
        at: end,
        end: b.len(),
    });
    out
}

/// A message of the intact file: (topic, log time, sequence, payload), and the record holding it.
type Msg = (String, u64, u32, Vec<u8>);

/// A message by its content.
fn msg(m: &cornerbot_runlog::RawMessage<'_>) -> Msg {
    (
        m.topic.to_owned(),
        m.log_time_ns,
        m.sequence,
        m.data.to_vec(),
    )
}

/// What the intact file holds, and where.
struct Intact {
    bytes: Vec<u8>,
    recs: Vec<Rec>,
    /// Each message, with the offset of the top-level record (chunk) holding it.
    messages: Vec<(Msg, usize)>,
    /// Each metadata record name and attachment name, with its record's offset.
    metadata: Vec<(String, usize)>,
    attachments: Vec<(String, usize)>,
}

fn intact(bytes: Vec<u8>) -> Intact {
    let recs = records(&bytes);
    let reader = LogReader::from_bytes("intact.mcap", bytes.clone()).unwrap();
    let topic = |id: u16| {
        reader
            .channels()
            .into_iter()
            .find(|c| c.id == id)
            .unwrap()
            .topic
    };
    let mut messages = Vec::new();
    let mut metadata = Vec::new();
    let mut attachments = Vec::new();
    for r in &recs {
        let body = r.body();
        match r.op {
            op::CHUNK => {
                // Uncompressed: 28 bytes of fields, the compression's length and name, the
                // records' length, the records.
                let clen =
                    u32::from_le_bytes(bytes[body.start + 28..body.start + 32].try_into().unwrap());
                if clen != 0 {
                    continue;
                }
                let mut p = body.start + 40;
                while p < body.end {
                    let e = p + 9 + u64_at(&bytes, p + 1) as usize;
                    if bytes[p] == op::MESSAGE {
                        let m = p + 9;
                        let id = u16::from_le_bytes([bytes[m], bytes[m + 1]]);
                        let seq = u32::from_le_bytes(bytes[m + 2..m + 6].try_into().unwrap());
                        let t = u64_at(&bytes, m + 6);
                        messages.push(((topic(id), t, seq, bytes[m + 22..e].to_vec()), r.at));
                    }
                    p = e;
                }
            }
            op::METADATA => {
                let n = u32::from_le_bytes(bytes[body.start..body.start + 4].try_into().unwrap());
                let s =
                    String::from_utf8(bytes[body.start + 4..body.start + 4 + n as usize].to_vec());
                metadata.push((s.unwrap(), r.at));
            }
            op::ATTACHMENT => {
                let p = body.start + 16;
                let n = u32::from_le_bytes(bytes[p..p + 4].try_into().unwrap());
                let s = String::from_utf8(bytes[p + 4..p + 4 + n as usize].to_vec());
                attachments.push((s.unwrap(), r.at));
            }
            _ => {}
        }
    }
    if reader
        .chunk_compressions()
        .keys()
        .any(|c| !c.is_empty() && c != "none")
    {
        // Compressed: only what the invariants of any damage need (every message, by content).
        messages = reader.messages().map(|m| (msg(&m), 0)).collect();
    }
    assert_eq!(messages.len() as u64, reader.message_count());
    Intact {
        bytes,
        recs,
        messages,
        metadata,
        attachments,
    }
}

/// One damage to the intact file.
#[derive(Clone, Debug)]
enum Damage {
    /// Flip bit `bit` of byte `at`.
    Flip { at: usize, bit: u8 },
    /// Keep the first `len` bytes.
    Cut { len: usize },
    /// The record `at..end` twice.
    Duplicate { at: usize, end: usize },
    /// `n` bytes of garbage inserted at `at`.
    Garbage { at: usize, n: usize },
}

impl Damage {
    fn apply(&self, b: &[u8]) -> Vec<u8> {
        match *self {
            Damage::Flip { at, bit } => {
                let mut v = b.to_vec();
                v[at] ^= 1 << bit;
                v
            }
            Damage::Cut { len } => b[..len].to_vec(),
            Damage::Duplicate { at, end } => [&b[..end], &b[at..end], &b[end..]].concat(),
            Damage::Garbage { at, n } => {
                let junk: Vec<u8> = (0..n).map(|i| (i as u8).wrapping_mul(37) ^ 0x5A).collect();
                [&b[..at], &junk[..], &b[at..]].concat()
            }
        }
    }

    /// The byte range of the intact file the damage touches: a record that overlaps it may be
    /// lost (`None`: nothing of the intact file is lost, only something added).
    fn touched(&self, len: usize) -> Option<Range<usize>> {
        match *self {
            Damage::Flip { at, .. } => Some(at..at + 1),
            Damage::Cut { len: l } => Some(l..len.max(l + 1)),
            Damage::Duplicate { .. } | Damage::Garbage { .. } => None,
        }
    }
}

/// A file on disk for the path-based readers, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("runlog-damage-campaign");
        std::fs::create_dir_all(&dir).unwrap();
        static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Scratch(dir.join(format!("{tag}-{}-{n}.mcap", std::process::id())))
    }
    fn write(&self, bytes: &[u8]) -> &Path {
        std::fs::write(&self.0, bytes).unwrap();
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// What the readers made of one damaged file.
#[derive(Debug, Default)]
struct Outcome {
    panics: Vec<&'static str>,
    /// Byte offsets the readers' errors named.
    offsets: Vec<(&'static str, Option<u64>)>,
    /// The messages, metadata names and attachment names `recover` kept (None: it kept nothing).
    kept: Option<(Vec<Msg>, Vec<String>, Vec<String>)>,
    /// `recoverable`'s messages, and `recover`'s.
    would_keep: Option<u64>,
    recovered: Option<u64>,
    notes: Vec<String>,
}

fn quiet<T>(f: impl FnOnce() -> T) -> Result<T, ()> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|_| ())
}

/// Run every reader over `bad`.
fn read_all(bad: &[u8], file: &Scratch) -> Outcome {
    let mut o = Outcome::default();
    let path = file.write(bad);
    let mut check = |what: &'static str, r: Result<Option<u64>, ()>| match r {
        Ok(off) => o.offsets.push((what, off)),
        Err(()) => o.panics.push(what),
    };
    check(
        "from_bytes",
        quiet(|| {
            LogReader::from_bytes("bad.mcap", bad.to_vec())
                .err()
                .and_then(|e| e.offset())
        }),
    );
    check(
        "from_bytes_partial",
        quiet(
            || match LogReader::from_bytes_partial("bad.mcap", bad.to_vec()) {
                Ok(p) => p.error.and_then(|e| e.offset()),
                Err(e) => e.offset(),
            },
        ),
    );
    check(
        "summarize",
        quiet(|| match summarize(path) {
            Ok(s) => s.damage.map(|d| d.offset),
            Err(e) => e.offset(),
        }),
    );
    check(
        "open_channels",
        quiet(|| {
            match LogReader::open_channels(path, |t| t.starts_with("/cornerbot/")) {
                Ok(p) => {
                    // Decode what was read, as a replay does.
                    for f in p.log.frames() {
                        if let Err(e) = f {
                            return e.offset();
                        }
                    }
                    p.error.and_then(|e| e.offset())
                }
                Err(e) => e.offset(),
            }
        }),
    );
    check(
        "chunk_stream",
        quiet(|| {
            if let Some(mut s) = ChunkStream::open(path, |t| t.starts_with("/cornerbot/")) {
                for i in 0..s.chunk_count() {
                    if s.chunk(i, |_| {}).is_none() {
                        break;
                    }
                }
                let _ = s.finish();
            }
            None
        }),
    );
    let would = quiet(|| recoverable(path).ok().map(|r| r.messages));
    match would {
        Ok(w) => o.would_keep = w,
        Err(()) => o.panics.push("recoverable"),
    }
    let file_out = Scratch::new("recovered-file");
    match quiet(|| cornerbot_runlog::recover::recover(path, &file_out.0)) {
        Ok(Ok(r)) => {
            o.notes
                .push(format!("recover(file): {}", r.messages_recovered));
        }
        Ok(Err(_)) => {}
        Err(()) => o.panics.push("recover(file)"),
    }
    match quiet(|| recover_bytes(bad)) {
        Err(()) => o.panics.push("recover_bytes"),
        Ok(Err(RecoverError::NothingKept { .. } | RecoverError::NotMcap { .. })) => {
            o.recovered = Some(0);
        }
        Ok(Err(e)) => o.notes.push(format!("recover_bytes failed: {e}")),
        Ok(Ok((out, report))) => {
            o.recovered = Some(report.messages_recovered);
            if let Ok(file) = std::fs::read(&file_out.0) {
                if file != out {
                    o.notes
                        .push("recover(file) output differs from recover_bytes'".into());
                }
            }
            match LogReader::from_bytes("recovered.mcap", out.clone()) {
                Err(e) => o
                    .notes
                    .push(format!("our reader refuses recover's output: {e}")),
                Ok(back) => {
                    let msgs = back.messages().map(|m| msg(&m)).collect();
                    let meta = back
                        .metadata()
                        .iter()
                        .map(|m| m.name.clone())
                        .filter(|n| n != cornerbot_runlog::recover::RECOVERY_RECORD)
                        .collect();
                    let att = back.attachments().into_iter().map(|a| a.name).collect();
                    o.kept = Some((msgs, meta, att));
                }
            }
            match mcap::MessageStream::new(&out).map(|s| s.collect::<Result<Vec<_>, _>>()) {
                Ok(Ok(v)) if v.len() as u64 == report.messages_recovered => {}
                Ok(Ok(v)) => o
                    .notes
                    .push(format!("mcap crate reads {} messages", v.len())),
                Ok(Err(e)) | Err(e) => o.notes.push(format!("mcap crate refuses: {e}")),
            }
            if let Err(e) = mcap::Summary::read(&out) {
                o.notes.push(format!("mcap crate's summary refuses: {e}"));
            }
        }
    }
    o
}

/// What the campaign found wrong with one damaged file.
fn judge(i: &Intact, rec: &Rec, d: &Damage, o: &Outcome) -> Vec<String> {
    let mut bad = Vec::new();
    for p in &o.panics {
        bad.push(format!("PANIC in {p}"));
    }
    bad.extend(
        o.notes
            .iter()
            .filter(|n| !n.starts_with("recover(file):"))
            .cloned(),
    );
    if o.would_keep.unwrap_or(0) != o.recovered.unwrap_or(0) {
        bad.push(format!(
            "inspect would keep {:?}, recover keeps {:?}",
            o.would_keep, o.recovered
        ));
    }
    // Where the error should point: at the damaged record (a cut file: at or before the cut),
    // or, for what only a whole-section checksum or count covers, at the record that checks it
    // (FORMAT.md, "Reading"): the data end (data-section CRC: the header and metadata
    // contents, a record whose opcode became an unknown one and is skipped), the
    // statistics record (counts: a duplicated record), a summary offset (its group: a summary
    // record duplicated or turned into another kind) or the footer (summary CRC: a summary
    // record's contents no index check covers). An insertion moves those records by its length.
    let (lo, hi, shift) = match *d {
        Damage::Cut { len } => (rec.at.min(len), len, 0),
        Damage::Garbage { at, n } => (at, at + n, n),
        Damage::Duplicate { at, end } => (at, end + (end - at), end - at),
        // A flipped opcode bit that makes it a private opcode (0x80 and up), which readers
        // skip as the specification says: the damage shows where the record is missed (a
        // later chunk using the channels it defined, or the data-section CRC).
        Damage::Flip { at, bit: 7 } if at == rec.at => (rec.at, i.bytes.len(), 0),
        // A flipped length: the walk frames the record to its new end and finds the damage
        // there, in the record that then seems to follow.
        Damage::Flip { at, .. } if rec.op != 0xFF && (rec.at + 1..rec.at + 9).contains(&at) => {
            let bad = d.apply(&i.bytes);
            let end = (u64_at(&bad, rec.at + 1) as usize).saturating_add(rec.at + 9);
            (rec.at, rec.end.max(end.min(i.bytes.len())) + 9, 0)
        }
        Damage::Flip { .. } => (rec.at, rec.end, 0),
    };
    let checks: Vec<usize> = i
        .recs
        .iter()
        .filter(|r| [0x0F, 0x0B, 0x0E, 0x02].contains(&r.op) && r.at >= rec.at)
        .map(|r| r.at + shift)
        .collect();
    for (what, off) in &o.offsets {
        if *what == "chunk_stream" {
            continue;
        }
        match off {
            Some(off) if checks.contains(&(*off as usize)) => {}
            Some(off) if (*off as usize) < lo || (*off as usize) > hi => bad.push(format!(
                "{what}: error at byte {off}, the damage is at {lo}..{hi}"
            )),
            _ => {}
        }
    }
    if ["from_bytes", "summarize"]
        .iter()
        .any(|w| o.offsets.iter().any(|(x, off)| x == w && off.is_none()))
    {
        bad.push("damage not seen".into());
    }
    // What `recover` must keep.
    let touched = d.touched(i.bytes.len());
    let lost = |at: usize| {
        let r = i.recs.iter().find(|r| r.at == at).unwrap();
        touched
            .as_ref()
            .is_some_and(|t| t.start < r.end && r.at < t.end)
    };
    let want: Vec<&Msg> = i
        .messages
        .iter()
        .filter(|(_, at)| !lost(*at))
        .map(|(m, _)| m)
        .collect();
    let want_meta: Vec<&String> = i
        .metadata
        .iter()
        .filter(|(_, at)| !lost(*at))
        .map(|(m, _)| m)
        .collect();
    let want_att: Vec<&String> = i
        .attachments
        .iter()
        .filter(|(_, at)| !lost(*at))
        .map(|(m, _)| m)
        .collect();
    let all: BTreeSet<&Msg> = i.messages.iter().map(|(m, _)| m).collect();
    let (msgs, meta, att) = match &o.kept {
        Some((m, me, a)) => (m.clone(), me.clone(), a.clone()),
        None => (Vec::new(), Vec::new(), Vec::new()),
    };
    let kept: BTreeSet<&Msg> = msgs.iter().collect();
    if msgs.iter().any(|m| !all.contains(m)) {
        bad.push("recover kept a message the original does not hold".into());
    }
    let missing = want.iter().filter(|m| !kept.contains(*m)).count();
    if missing > 0 {
        bad.push(format!(
            "recover lost {missing} of the {} messages outside the damage",
            want.len()
        ));
    }
    // Inserted bytes move every record after them, so the summary's offsets no longer help,
    // and a metadata record, which has no checksum, cannot be told from noise by a search: it
    // is searched past (FORMAT.md), the one loss the campaign accepts.
    let want_meta: Vec<&String> = match d {
        Damage::Garbage { .. } => Vec::new(),
        _ => want_meta,
    };
    let missing_meta: Vec<_> = want_meta.iter().filter(|m| !meta.contains(m)).collect();
    if !missing_meta.is_empty() {
        bad.push(format!("recover lost metadata {missing_meta:?}"));
    }
    let missing_att: Vec<_> = want_att.iter().filter(|m| !att.contains(m)).collect();
    if !missing_att.is_empty() {
        bad.push(format!("recover lost attachments {missing_att:?}"));
    }
    bad
}

/// The damages the campaign makes to record `r` of `i`.
fn damages(i: &Intact, r: &Rec) -> Vec<(String, Damage)> {
    let mut v = Vec::new();
    let len = i.bytes.len();
    if r.op == 0xFF {
        for k in 0..8 {
            v.push((
                format!("flip end magic byte {k}"),
                Damage::Flip {
                    at: r.at + k,
                    bit: (k % 8) as u8,
                },
            ));
        }
    } else {
        for bit in [0u8, 3, 7] {
            v.push((
                format!("flip opcode bit {bit}"),
                Damage::Flip { at: r.at, bit },
            ));
        }
        for (byte, bit) in [(0usize, 0u8), (0, 5), (1, 2), (3, 0), (7, 7)] {
            v.push((
                format!("flip length byte {byte} bit {bit}"),
                Damage::Flip {
                    at: r.at + 1 + byte,
                    bit,
                },
            ));
        }
        let body = r.body();
        // Every byte of the first 48 of the body (each field of every fixed layout), a bit
        // each, then the middle and the last byte.
        let mut at: Vec<usize> = body.clone().take(48).collect();
        if body.len() > 48 {
            at.push((body.start + body.end) / 2);
            at.push(body.end - 1);
        }
        for p in at {
            v.push((
                format!("flip body byte {} bit {}", p - body.start, p % 8),
                Damage::Flip {
                    at: p,
                    bit: (p % 8) as u8,
                },
            ));
        }
        v.push((
            "duplicate".into(),
            Damage::Duplicate {
                at: r.at,
                end: r.end,
            },
        ));
    }
    for cut in [r.at + 1, r.at + 9, (r.at + r.end) / 2, r.end - 1, r.end] {
        if cut < len && cut > r.at {
            v.push((format!("cut at +{}", cut - r.at), Damage::Cut { len: cut }));
        }
    }
    v.push((
        "garbage before (20 bytes)".into(),
        Damage::Garbage { at: r.at, n: 20 },
    ));
    v.push((
        "garbage before (1 byte)".into(),
        Damage::Garbage { at: r.at, n: 1 },
    ));
    v
}

/// The records the campaign damages: every kind, the first, second and last of each.
fn chosen(recs: &[Rec]) -> Vec<&Rec> {
    let mut out = Vec::new();
    let ops: BTreeSet<u8> = recs.iter().map(|r| r.op).collect();
    for o in ops {
        let of: Vec<&Rec> = recs.iter().filter(|r| r.op == o).collect();
        let mut pick: Vec<usize> = vec![0, 1, of.len() - 1];
        if o == op::CHUNK && of.len() <= 12 {
            pick = (0..of.len()).collect();
        }
        pick.sort();
        pick.dedup();
        for k in pick.into_iter().filter(|&k| k < of.len()) {
            out.push(of[k]);
        }
    }
    out.sort_by_key(|r| r.at);
    out
}

#[test]
fn every_record_damaged_every_way() {
    // DAMAGE_CAMPAIGN_LOG=FILE runs the campaign on another (uncompressed) log, e.g. a physics
    // run's; DAMAGE_REPORT=1 prints every case.
    let log = match std::env::var_os("DAMAGE_CAMPAIGN_LOG") {
        Some(p) => std::fs::read(p).unwrap(),
        None => synthetic::run_bytes(21, 60).0,
    };
    let i = intact(log);
    let file = Scratch::new("campaign");
    let mut failures = Vec::new();
    let mut cases = 0;
    let report = std::env::var_os("DAMAGE_REPORT").is_some();
    for r in chosen(&i.recs) {
        for (what, d) in damages(&i, r) {
            cases += 1;
            let bad = d.apply(&i.bytes);
            let o = read_all(&bad, &file);
            let found = judge(&i, r, &d, &o);
            if report {
                eprintln!(
                    "{} @{} {what}: recovered {:?} {:?}",
                    name(r.op),
                    r.at,
                    o.recovered,
                    o.offsets
                );
            }
            for f in found {
                if report {
                    eprintln!("FINDING {} at {}, {what}: {f}", name(r.op), r.at);
                }
                failures.push(format!(
                    "{} at {} ({}..{}), {what}: {f}",
                    name(r.op),
                    r.at,
                    r.at,
                    r.end
                ));
            }
        }
    }
    eprintln!("{cases} damaged files, {} findings", failures.len());
    for f in &failures {
        eprintln!("{f}");
    }
    assert!(failures.is_empty(), "{} findings", failures.len());
}

/// `recover` of `bad`: the metadata names (without the recovery record), attachment names and
/// message count it keeps, after checking that `inspect` would keep as many.
fn kept(bad: &[u8]) -> (Vec<String>, Vec<String>, u64) {
    let file = Scratch::new("kept");
    let o = read_all(bad, &file);
    assert!(o.panics.is_empty(), "{:?}", o.panics);
    assert_eq!(o.would_keep, o.recovered);
    let (msgs, meta, att) = o.kept.expect("recover keeps something");
    (meta, att, msgs.len() as u64)
}

fn names(v: &[(String, usize)]) -> Vec<String> {
    v.iter().map(|(n, _)| n.clone()).collect()
}

#[test]
fn a_broken_length_field_costs_no_metadata_or_attachment_after_it() {
    // Before, the search for the next chunk skipped the run's metadata and attachments, which
    // the recorder writes between its definitions chunk and the first chunk of messages: a
    // flipped bit in that chunk's length field lost the run's description (`cornerbot.run`),
    // which `replay` needs. Now the walk resumes at the next record the summary indexes.
    let i = intact(synthetic::run_bytes(23, 60).0);
    let first = i.recs.iter().find(|r| r.op == op::CHUNK).unwrap();
    assert!(
        i.metadata.iter().all(|m| m.1 > first.at),
        "metadata after it"
    );
    for (byte, bit) in [(0, 4), (2, 1), (5, 0)] {
        let bad = Damage::Flip {
            at: first.at + 1 + byte,
            bit,
        }
        .apply(&i.bytes);
        let (meta, att, messages) = kept(&bad);
        assert_eq!(meta, names(&i.metadata), "length byte {byte}");
        assert_eq!(att, names(&i.attachments), "length byte {byte}");
        // It held only definitions, taken from the summary: every message is kept.
        assert_eq!(messages, i.messages.len() as u64, "length byte {byte}");
    }
    // The same for a metadata record whose field lengths no longer agree: only it is lost.
    let run = i.recs.iter().find(|r| r.op == op::METADATA).unwrap();
    let bad = Damage::Flip {
        at: run.at + 9 + 1,
        bit: 2,
    }
    .apply(&i.bytes);
    let (meta, att, messages) = kept(&bad);
    assert_eq!(meta, names(&i.metadata)[1..]);
    assert_eq!(att, names(&i.attachments));
    assert_eq!(messages, i.messages.len() as u64);
}

#[test]
fn garbage_before_an_attachment_costs_no_attachment() {
    // Inserted bytes move everything after them, so the summary cannot say where records are;
    // the search past the damage now stops at an attachment whose CRC checks, as at a chunk
    // (before, both attachments, between the metadata and the first chunk of messages, were
    // skipped).
    let i = intact(synthetic::run_bytes(24, 60).0);
    let a = i.recs.iter().find(|r| r.op == op::ATTACHMENT).unwrap();
    let (meta, att, messages) = kept(&Damage::Garbage { at: a.at, n: 20 }.apply(&i.bytes));
    assert_eq!(meta, names(&i.metadata));
    assert_eq!(att, names(&i.attachments));
    assert_eq!(messages, i.messages.len() as u64);
}

#[test]
fn a_damaged_summary_index_is_reported_at_itself() {
    // Before, any changed summary record was "summary section CRC mismatch" at the footer: the
    // index records are now checked against the records they index (and the statistics' time
    // range against the messages), so the error names the damaged record.
    let i = intact(synthetic::run_bytes(25, 60).0);
    // (opcode, a body byte in a field the check compares: an offset, or a time).
    let fields = [
        (0x08, 16),
        (0x08, 0),
        (0x09 + 1, 0),
        (0x0D, 0),
        (0x0E, 1),
        (0x0B, 26),
    ];
    for (opcode, byte) in fields {
        let r = i.recs.iter().find(|r| r.op == opcode).unwrap();
        let bad = Damage::Flip {
            at: r.at + 9 + byte,
            bit: 1,
        }
        .apply(&i.bytes);
        let err = LogReader::from_bytes("bad.mcap", bad).unwrap_err();
        assert_eq!(err.offset(), Some(r.at as u64), "{}: {err}", name(opcode));
    }
}

/// The invariants that hold for any damage: no reader panics, an error's offset lies within the
/// file, `recover`'s output reads (our reader and the `mcap` crate's) and holds only messages of
/// the original with identical payloads, and `inspect`'s "would keep" is what `recover` keeps.
fn any_damage_invariants(i: &Intact, bad: &[u8], file: &Scratch) -> Result<(), String> {
    let o = read_all(bad, file);
    if !o.panics.is_empty() {
        return Err(format!("panics in {:?}", o.panics));
    }
    if let Some(n) = o.notes.iter().find(|n| !n.starts_with("recover(file):")) {
        return Err(n.clone());
    }
    for (what, off) in &o.offsets {
        if off.is_some_and(|off| off > bad.len() as u64) {
            return Err(format!("{what}: error at byte {off:?}, past the end"));
        }
    }
    if o.would_keep.unwrap_or(0) != o.recovered.unwrap_or(0) {
        return Err(format!(
            "inspect would keep {:?}, recover keeps {:?}",
            o.would_keep, o.recovered
        ));
    }
    let all: BTreeSet<&Msg> = i.messages.iter().map(|(m, _)| m).collect();
    if let Some((msgs, _, _)) = &o.kept {
        if let Some(m) = msgs.iter().find(|m| !all.contains(m)) {
            return Err(format!(
                "recover kept a message not in the original: {:?}",
                (&m.0, m.1)
            ));
        }
        if o.recovered != Some(msgs.len() as u64) {
            return Err("recover's count differs from its output's".into());
        }
    }
    Ok(())
}

mod random {
    use super::*;
    use proptest::prelude::*;

    fn log() -> &'static Intact {
        static LOG: std::sync::OnceLock<Intact> = std::sync::OnceLock::new();
        LOG.get_or_init(|| intact(synthetic::run_bytes(22, 60).0))
    }

    fn lz4_log() -> &'static Intact {
        static LOG: std::sync::OnceLock<Intact> = std::sync::OnceLock::new();
        LOG.get_or_init(|| {
            let config = cornerbot_runlog::RecorderConfig {
                compression: cornerbot_runlog::Compression::Lz4,
                ..synthetic::config(26)
            };
            let mut rec =
                cornerbot_runlog::Recorder::new(std::io::Cursor::new(Vec::new()), config).unwrap();
            synthetic::record(&mut rec, 26, 60, |_| {}).unwrap();
            intact(rec.finish().unwrap().into_inner())
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

        #[test]
        fn one_to_three_flipped_bits(flips in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..8), 1..=3)) {
            let i = log();
            let mut bad = i.bytes.clone();
            for (at, bit) in &flips {
                let n = bad.len();
                bad[at.index(n)] ^= 1 << bit;
            }
            let file = Scratch::new("random-flip");
            prop_assert_eq!(any_damage_invariants(i, &bad, &file), Ok(()));
        }

        #[test]
        fn flipped_bits_in_an_lz4_log(flips in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..8), 1..=3)) {
            let i = lz4_log();
            let mut bad = i.bytes.clone();
            for (at, bit) in &flips {
                let n = bad.len();
                bad[at.index(n)] ^= 1 << bit;
            }
            let file = Scratch::new("random-lz4");
            prop_assert_eq!(any_damage_invariants(i, &bad, &file), Ok(()));
        }

        #[test]
        fn cut_anywhere(at in any::<prop::sample::Index>(), flip in any::<Option<(prop::sample::Index, u8)>>()) {
            let i = log();
            let mut bad = i.bytes[..at.index(i.bytes.len())].to_vec();
            if let Some((p, bit)) = flip.filter(|_| !bad.is_empty()) {
                let n = bad.len();
                bad[p.index(n)] ^= 1 << (bit % 8);
            }
            let file = Scratch::new("random-cut");
            prop_assert_eq!(any_damage_invariants(i, &bad, &file), Ok(()));
        }
    }
}
