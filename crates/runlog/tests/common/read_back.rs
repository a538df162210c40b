//! A log's messages read back in comparable form, for the tests that check that a compressed
//! (or rebuilt) log reads exactly as its original.

use cornerbot_runlog::{ChunkStream, LogReader};

/// (topic, sequence, log time, publish time, payload) of one message.
pub type Message = (String, u32, u64, u64, Vec<u8>);

/// The messages of `log` on the topics `wanted` accepts, in file order.
pub fn messages(log: &LogReader, wanted: impl Fn(&str) -> bool) -> Vec<Message> {
    log.messages()
        .filter(|m| wanted(m.topic))
        .map(|m| {
            (
                m.topic.to_owned(),
                m.sequence,
                m.log_time_ns,
                m.publish_time_ns,
                m.data.to_vec(),
            )
        })
        .collect()
}

/// The project channels, which replay reads.
pub fn project(topic: &str) -> bool {
    topic.starts_with("/cornerbot/")
}

/// What a `ChunkStream` over `path`'s project chunks yields (channel, log time, payload), and
/// whether its `finish` accepts the pass.
pub fn streamed(path: &std::path::Path) -> (Vec<(u16, u64, Vec<u8>)>, bool) {
    let mut s = ChunkStream::open(path, project).expect("opens through the summary");
    let mut out = Vec::new();
    for i in 0..s.chunk_count() {
        s.chunk(i, |m| {
            out.push((m.channel_id, m.log_time_ns, m.data.to_vec()))
        })
        .expect("chunk reads");
    }
    (out, s.finish())
}
