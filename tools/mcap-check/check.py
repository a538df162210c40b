#!/usr/bin/env python3
"""Independent check of a cornerbot run log, using the reference Python MCAP reader.

Asserts a log's channels, schema names and encodings, message counts, summary statistics and
metadata, and validates every JSON message against its channel's JSON Schema. Exits 0 when
every check passes, 1 when any fails (all failures are listed), 2 on bad usage.

    pip install mcap jsonschema
    python3 tools/mcap-check/check.py RUN.mcap --expect EXPECT.json
    python3 tools/mcap-check/check.py RUN.mcap --count /cornerbot/frames=500 \
        --schema /cornerbot/frames=cornerbot.SensorFrame

--expect takes a JSON file (or inline JSON text) of the form

    {"channels": {"/cornerbot/frames": {"schema": "cornerbot.SensorFrame",
                                        "schema_encoding": "jsonschema",
                                        "message_encoding": "json", "count": 500}, ...},
     "exact_channels": true,
     "metadata": {"cornerbot.run": ["seed", ...]},
     "attachments": ["scenarios/x.ron"]}

Every key is optional. `cargo run -p cornerbot-runlog --example sample_log` prints one.
"""

import argparse
import json
import sys
from collections import Counter, defaultdict

try:
    import jsonschema
    from mcap.reader import NonSeekingReader, make_reader
except ImportError as e:  # pragma: no cover - environment problem, not a check failure
    print(f"check.py needs the `mcap` and `jsonschema` packages (pip install mcap jsonschema; on an "
          f"externally managed Python, in a venv: see tools/mcap-check/README.md): {e}",
          file=sys.stderr)
    sys.exit(2)

MAX_REPORTED_INVALID = 20


def load_expect(ap, arg):
    """The --expect object; bad usage (exit status 2) if it cannot be read or is no JSON object."""
    if arg is None:
        return {}
    text, where = arg, "--expect"
    if not arg.lstrip().startswith("{"):
        where = f"--expect {arg}"
        try:
            with open(arg, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            ap.error(f"{where}: cannot read: {e.strerror}")
    try:
        expect = json.loads(text)
    except ValueError as e:
        ap.error(f"{where}: not JSON: {e}")
    if not isinstance(expect, dict):
        ap.error(f"{where}: want a JSON object, got {type(expect).__name__}")
    return expect


def parse_pairs(ap, pairs, what, convert=str):
    out = {}
    for p in pairs or []:
        topic, sep, value = p.rpartition("=")
        if not sep or not topic:
            ap.error(f"--{what} wants TOPIC=VALUE, got {p!r}")
        try:
            out[topic] = convert(value)
        except ValueError:
            ap.error(f"--{what} {p}: {value!r} is not a whole number")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", help="the .mcap log")
    ap.add_argument("--expect", help="JSON file or inline JSON with the expected contents")
    ap.add_argument("--count", action="append", metavar="TOPIC=N", help="expected message count")
    ap.add_argument("--schema", action="append", metavar="TOPIC=NAME", help="expected schema name")
    ap.add_argument("--exact-channels", action="store_true",
                    help="fail on channels not named in the expectations")
    args = ap.parse_args(argv)

    expect = load_expect(ap, args.expect)
    try:
        with open(args.file, "rb"):
            pass
    except OSError as e:
        ap.error(f"{args.file}: cannot open: {e.strerror}")
    channels_expected = {t: dict(spec) for t, spec in expect.get("channels", {}).items()}
    for t, n in parse_pairs(ap, args.count, "count", int).items():
        channels_expected.setdefault(t, {})["count"] = n
    for t, name in parse_pairs(ap, args.schema, "schema").items():
        channels_expected.setdefault(t, {})["schema"] = name
    exact = args.exact_channels or bool(expect.get("exact_channels", False))

    failures = []

    def fail(msg):
        failures.append(msg)

    header, channels, schemas, stats = None, {}, {}, None
    metadata, attachments, counts = {}, [], Counter()
    try:
        # Pass 1: indexed reading (summary, chunk indexes), log-time order.
        with open(args.file, "rb") as f:
            reader = make_reader(f)
            header = reader.get_header()
            summary = reader.get_summary()
            if summary is None:
                fail("file has no summary section (not finished, or not indexed)")
                channels, schemas, stats = {}, {}, None
            else:
                channels, schemas, stats = summary.channels, summary.schemas, summary.statistics
            metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            attachments = [a.name for a in reader.iter_attachments()]

            validators = {}
            for sid, s in schemas.items():
                if s.encoding != "jsonschema":
                    continue
                try:
                    doc = json.loads(s.data)
                    cls = jsonschema.validators.validator_for(doc)
                    cls.check_schema(doc)
                    validators[sid] = cls(doc)
                except (ValueError, jsonschema.SchemaError) as e:
                    fail(f"schema {s.name} (id {sid}) is not a valid JSON Schema: {e}")

            counts = Counter()
            invalid = 0
            last_time = {}
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                counts[channel.topic] += 1
                prev = last_time.get(channel.id)
                if prev is not None and message.log_time < prev:
                    fail(f"{channel.topic}: log time goes back at sequence {message.sequence}")
                last_time[channel.id] = message.log_time
                if channel.message_encoding != "json":
                    continue
                try:
                    value = json.loads(message.data)
                except ValueError as e:
                    invalid += 1
                    if invalid <= MAX_REPORTED_INVALID:
                        fail(f"{channel.topic} @ {message.log_time} ns: not JSON: {e}")
                    continue
                v = validators.get(channel.schema_id)
                if v is None:
                    continue
                for err in v.iter_errors(value):
                    invalid += 1
                    if invalid <= MAX_REPORTED_INVALID:
                        path = "/".join(str(p) for p in err.absolute_path)
                        fail(f"{channel.topic} @ {message.log_time} ns: /{path}: {err.message}")
            if invalid > MAX_REPORTED_INVALID:
                fail(f"... {invalid - MAX_REPORTED_INVALID} more invalid messages")

        # Pass 2: plain streaming read, which ignores the index; both must see the same messages.
        with open(args.file, "rb") as f:
            streamed = Counter(ch.topic for _, ch, _ in NonSeekingReader(f).iter_messages())
        if streamed != counts:
            fail(f"indexed and streamed reads disagree: {dict(counts)} vs {dict(streamed)}")

    except Exception as e:  # the reference reader's errors are check failures too
        fail(f"reading failed: {type(e).__name__}: {e}")

    if stats is not None:
        by_id = {cid: ch.topic for cid, ch in channels.items()}
        stat_counts = Counter()
        for cid, n in stats.channel_message_counts.items():
            stat_counts[by_id.get(cid, f"<unknown channel {cid}>")] += n
        if +stat_counts != +counts:
            fail(f"statistics count {dict(stat_counts)}, the file holds {dict(counts)}")
        if stats.message_count != sum(counts.values()):
            fail(f"statistics say {stats.message_count} messages, the file holds {sum(counts.values())}")

    topics = defaultdict(list)
    for ch in channels.values():
        topics[ch.topic].append(ch)
    for topic, spec in channels_expected.items():
        chans = topics.get(topic)
        if not chans:
            fail(f"{topic}: channel missing")
            continue
        for ch in chans:
            schema = schemas.get(ch.schema_id)
            name = schema.name if schema else ""
            encoding = schema.encoding if schema else ""
            if "schema" in spec and name != spec["schema"]:
                fail(f"{topic}: schema {name!r}, expected {spec['schema']!r}")
            if "schema_encoding" in spec and encoding != spec["schema_encoding"]:
                fail(f"{topic}: schema encoding {encoding!r}, expected {spec['schema_encoding']!r}")
            if "message_encoding" in spec and ch.message_encoding != spec["message_encoding"]:
                fail(f"{topic}: message encoding {ch.message_encoding!r}, "
                     f"expected {spec['message_encoding']!r}")
        if "count" in spec and counts[topic] != spec["count"]:
            fail(f"{topic}: {counts[topic]} messages, expected {spec['count']}")
    if exact:
        for topic in sorted(set(topics) - set(channels_expected)):
            fail(f"{topic}: unexpected channel")

    for name, keys in expect.get("metadata", {}).items():
        if name not in metadata:
            fail(f"metadata record {name!r} missing")
            continue
        for k in keys:
            if k not in metadata[name]:
                fail(f"metadata record {name!r} lacks key {k!r}")
    for name in expect.get("attachments", []):
        if name not in attachments:
            fail(f"attachment {name!r} missing")

    total = sum(counts.values())
    library = header.library if header else "?"
    print(f"{args.file}: library {library!r}, {len(channels)} channels, {total} messages, "
          f"{len(metadata)} metadata records, {len(attachments)} attachments")
    for topic in sorted(counts):
        print(f"  {topic:<26} {counts[topic]:>8}")
    if failures:
        for msg in failures:
            print(f"FAIL: {msg}")
        print(f"mcap-check: {len(failures)} check(s) failed")
        return 1
    print("mcap-check: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
