#!/usr/bin/env python3
"""Self-test of check.py: it must pass a good log and fail each kind of bad one.

    python3 tools/mcap-check/test_check.py        (stdlib unittest; needs mcap and jsonschema)

Bad logs are written here with the reference Python MCAP writer, using the schema files that
crates/runlog embeds, so this test does not depend on the Rust recorder.
"""

import io
import json
import os
import sys
import tempfile
import unittest
from contextlib import redirect_stdout

from mcap.writer import Writer

HERE = os.path.dirname(os.path.abspath(__file__))
SCHEMAS = os.path.join(HERE, "..", "..", "crates", "runlog", "schemas")
sys.path.insert(0, HERE)
import check  # noqa: E402


def schema_bytes(name):
    with open(os.path.join(SCHEMAS, name + ".json"), "rb") as f:
        return f.read()


FRAME = {"seq": 0, "board_time_us": 1000, "ranges": [1, 2, 3, 4, 5], "encoders": [0, 0]}


def write_log(path, frames, schema_name="cornerbot.SensorFrame", finish=True):
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(library="test_check")
        sid = w.register_schema(schema_name, "jsonschema", schema_bytes("cornerbot.SensorFrame"))
        cid = w.register_channel("/cornerbot/frames", "json", sid)
        for i, fr in enumerate(frames):
            w.add_message(cid, log_time=i * 20_000_000, data=json.dumps(fr).encode(),
                          publish_time=i * 20_000_000, sequence=i)
        w.add_metadata("cornerbot.run", {"seed": "1"})
        if finish:
            w.finish()


def run(*argv):
    out = io.StringIO()
    with redirect_stdout(out):
        rc = check.main(list(argv))
    return rc, out.getvalue()


class CheckTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.path = os.path.join(self.dir.name, "t.mcap")

    def tearDown(self):
        self.dir.cleanup()

    def expect(self, count=3, schema="cornerbot.SensorFrame"):
        return json.dumps({
            "channels": {"/cornerbot/frames": {"schema": schema, "schema_encoding": "jsonschema",
                                               "message_encoding": "json", "count": count}},
            "exact_channels": True,
            "metadata": {"cornerbot.run": ["seed"]},
        })

    def test_good_log_passes(self):
        write_log(self.path, [FRAME] * 3)
        rc, out = run(self.path, "--expect", self.expect())
        self.assertEqual(rc, 0, out)

    def test_wrong_count_fails(self):
        write_log(self.path, [FRAME] * 3)
        rc, out = run(self.path, "--expect", self.expect(count=4))
        self.assertEqual(rc, 1, out)
        self.assertIn("3 messages, expected 4", out)
        rc, out = run(self.path, "--count", "/cornerbot/frames=2")
        self.assertEqual(rc, 1, out)

    def test_wrong_schema_name_fails(self):
        write_log(self.path, [FRAME] * 3, schema_name="cornerbot.Other")
        rc, out = run(self.path, "--expect", self.expect())
        self.assertEqual(rc, 1, out)
        self.assertIn("expected 'cornerbot.SensorFrame'", out)

    def test_invalid_message_fails(self):
        bad = dict(FRAME, ranges=[1, 2, 3, 4, 2000])
        write_log(self.path, [FRAME, bad, FRAME])
        rc, out = run(self.path, "--expect", self.expect())
        self.assertEqual(rc, 1, out)
        self.assertIn("/ranges/4", out)

    def test_missing_channel_and_metadata_fail(self):
        write_log(self.path, [FRAME] * 3)
        rc, out = run(self.path, "--count", "/odom=1", "--expect",
                      json.dumps({"metadata": {"cornerbot.run": ["robot"]}}))
        self.assertEqual(rc, 1, out)
        self.assertIn("/odom: channel missing", out)
        self.assertIn("lacks key 'robot'", out)

    def test_unexpected_channel_fails_when_exact(self):
        write_log(self.path, [FRAME] * 3)
        rc, out = run(self.path, "--count", "/odom=0", "--exact-channels")
        self.assertEqual(rc, 1, out)
        self.assertIn("/cornerbot/frames: unexpected channel", out)

    def test_unfinished_log_fails(self):
        write_log(self.path, [FRAME] * 3, finish=False)
        rc, out = run(self.path, "--expect", self.expect())
        self.assertEqual(rc, 1, out)
        self.assertIn("FAIL", out)


if __name__ == "__main__":
    unittest.main()
