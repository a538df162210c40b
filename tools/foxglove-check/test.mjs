// The checker's own tests (`node --test tools/foxglove-check/`): small MCAP files written with
// @mcap/core's writer, one good and several each broken in one way, and what check.mjs says.

import { after, test } from "node:test";
import assert from "node:assert/strict";
import { spawnSync } from "node:child_process";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { createRequire } from "node:module";
import { McapWriter, TempBuffer } from "@mcap/core";
import * as zstd from "@foxglove/wasm-zstd";

const require = createRequire(import.meta.url);
const official = require("@foxglove/schemas/jsonschema");
const CHECK = new URL("./check.mjs", import.meta.url).pathname;
const dir = mkdtempSync(join(tmpdir(), "foxglove-check-"));
after(() => rmSync(dir, { recursive: true, force: true }));

const goodLog = (t) => ({
  timestamp: { sec: 1, nsec: t },
  level: 2,
  message: "corner",
  name: "mapper",
  file: "",
  line: 0,
});

/** Writes a log with one `foxglove.Log` channel; returns its path. */
async function writeLog(name, { schema = official.Log, messages = [goodLog(5)], compress, schemaName = "foxglove.Log", topic = "/log" } = {}) {
  await zstd.isLoaded;
  const buf = new TempBuffer();
  const w = new McapWriter({
    writable: buf,
    compressChunk: compress ? (data) => ({ compression: "zstd", compressedData: zstd.compress(data) }) : undefined,
  });
  await w.start({ profile: "", library: "foxglove-check test" });
  const schemaId = await w.registerSchema({
    name: schemaName,
    encoding: "jsonschema",
    data: new TextEncoder().encode(JSON.stringify(schema)),
  });
  const channelId = await w.registerChannel({ topic, schemaId, messageEncoding: "json", metadata: new Map() });
  let seq = 0;
  for (const m of messages) {
    await w.addMessage({
      channelId,
      sequence: seq,
      logTime: 1_000_000_000n + BigInt(seq),
      publishTime: 1_000_000_000n + BigInt(seq),
      data: new TextEncoder().encode(typeof m === "string" ? m : JSON.stringify(m)),
    });
    seq += 1;
  }
  await w.end();
  const path = join(dir, `${name}.mcap`);
  writeFileSync(path, buf.get());
  return path;
}

const writeScene = (name, schema, messages) =>
  writeLog(name, { schema, messages, schemaName: "foxglove.SceneUpdate", topic: "/scene" });

function check(...args) {
  const r = spawnSync(process.execPath, [CHECK, ...args], { encoding: "utf8" });
  return { status: r.status, out: r.stdout + r.stderr };
}

test("a log that follows the official schema passes, compressed or not", async () => {
  for (const compress of [false, true]) {
    const r = check(await writeLog(`good-${compress}`, { compress, messages: [goodLog(1), goodLog(2)] }));
    assert.equal(r.status, 0, r.out);
    assert.match(r.out, /\/log +foxglove\.Log +2 msgs {2}2\/2 valid, embedded schema same/);
    assert.match(r.out, compress ? /compression: zstd/ : /compression: none/);
  }
});

test("a missing required field is named by channel, log time and pointer", async () => {
  const { line: _line, ...bad } = goodLog(3);
  const r = check(await writeLog("missing", { messages: [goodLog(1), bad] }));
  assert.equal(r.status, 1, r.out);
  assert.match(r.out, /FAIL \/log: message at log time 1\.000000001 s \(1000000001 ns\): \/: must have required property 'line'/);
});

test("a wrong enum number or type is named by its pointer", async () => {
  const r = check(await writeLog("enum", { messages: [{ ...goodLog(1), level: 7 }, { ...goodLog(1), timestamp: { sec: -1, nsec: 0 } }] }));
  assert.equal(r.status, 1, r.out);
  assert.match(r.out, /log time 1\.000000000 s .*: \/level: must match exactly one schema in oneOf/);
  assert.doesNotMatch(r.out, /must be equal to constant/);
  assert.match(r.out, /log time 1\.000000001 s .*: \/timestamp\/sec: must be >= 0/);
});

test("a field the official schema does not declare fails", async () => {
  const r = check(await writeLog("extra", { messages: [{ ...goodLog(1), stamp: 3 }] }));
  assert.equal(r.status, 1, r.out);
  assert.match(r.out, /\/stamp: field not in the official schema/);
});

test("a message that is not JSON fails", async () => {
  const r = check(await writeLog("notjson", { messages: ["{nope"] }));
  assert.equal(r.status, 1, r.out);
  assert.match(r.out, /is not JSON/);
});

test("an embedded schema that differs from the official one fails", async () => {
  const schema = structuredClone(official.Log);
  delete schema.properties.file;
  schema.required = schema.required.filter((f) => f !== "file");
  schema.properties.line.type = "number";
  const r = check(await writeLog("schema", { schema, messages: [goodLog(1)] }));
  assert.equal(r.status, 1, r.out);
  assert.match(r.out, /differs from the official one at \/: property "file" missing/);
  assert.match(r.out, /at \/properties\/line: type number, official integer/);
});

test("requiring more official fields is a note, a failure with --strict-layout", async () => {
  const schema = structuredClone(official.Log);
  schema.properties.timestamp.required = ["sec", "nsec"];
  const log = await writeLog("stricter", { schema, messages: [goodLog(1)] });
  const r = check(log);
  assert.equal(r.status, 0, r.out);
  assert.match(r.out, /note: embedded foxglove\.Log \/properties\/timestamp: required \["nsec","sec"\], official \[\]/);
  assert.match(r.out, /embedded schema same \(narrower: 1 note\(s\)\)/);
  const strict = check("--strict-layout", log);
  assert.equal(strict.status, 1, strict.out);
  assert.match(strict.out, /FAIL \/log: embedded schema foxglove\.Log differs .* at \/properties\/timestamp: required/);
});

test("an array described by a placeholder must stay empty", async () => {
  const schema = structuredClone(official.SceneUpdate);
  schema.properties.entities.items.properties.cubes.items = { title: "foxglove.CubePrimitive", type: "object", properties: {} };
  const entity = (cubes) => ({
    timestamp: { sec: 0, nsec: 0 }, frame_id: "world", id: "e", lifetime: { sec: 0, nsec: 0 },
    frame_locked: false, metadata: [], arrows: [], cubes, spheres: [], cylinders: [], lines: [],
    triangles: [], texts: [], models: [],
  });
  const cube = { pose: { position: { x: 0, y: 0, z: 0 }, orientation: { x: 0, y: 0, z: 0, w: 1 } },
    size: { x: 1, y: 1, z: 1 }, color: { r: 1, g: 1, b: 1, a: 1 } };
  const ok = await writeScene("placeholder-ok", schema, [{ deletions: [], entities: [entity([])] }]);
  const bad = await writeScene("placeholder-bad", schema, [{ deletions: [], entities: [entity([cube])] }]);
  const r = check(ok);
  assert.equal(r.status, 0, r.out);
  assert.match(r.out, /cubes\/items: items not described \(placeholder\)/);
  const rb = check(bad);
  assert.equal(rb.status, 1, rb.out);
  assert.match(rb.out, /\/entities\/0\/cubes: not empty, but the embedded schema does not describe its items/);
});

test("bad usage and unreadable files exit with status 2", async () => {
  assert.equal(check().status, 2);
  assert.equal(check("--bogus", "x.mcap").status, 2);
  const notMcap = join(dir, "not.mcap");
  writeFileSync(notMcap, "hello");
  const r = check(notMcap);
  assert.equal(r.status, 2, r.out);
  assert.match(r.out, /not\.mcap: cannot read/);
});
