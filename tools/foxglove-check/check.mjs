#!/usr/bin/env node
// Checks cornerbot MCAP logs the way Foxglove reads them: with @mcap/core's indexed reader (as
// Foxglove opens a seekable file, with its own wasm lz4/zstd decoders) and against the OFFICIAL
// JSON Schemas of @foxglove/schemas, not the copies the log embeds.
//
// For each channel whose schema name is a Foxglove well-known type (`foxglove.*`) it checks:
//   - the encodings are `jsonschema` / `json`;
//   - the schema the log embeds has the same object layout as the official one: at every object,
//     the same property names, the same required fields, the same types and enum numbers. Two
//     narrowings are notes, not failures (failures with --strict-layout): requiring more of the
//     official fields (cornerbot requires `sec` and `nsec` of every time), and an array whose
//     items are an empty-`properties` placeholder, where every message must then leave it empty;
//   - every message parses as JSON, validates against the official schema (ajv), and has no
//     field the official schema does not declare (Foxglove would silently ignore it).
// It reads every message of every channel (so every chunk is decompressed and CRC-checked), prints
// one summary line per channel, and names each failure by channel, log time and JSON pointer.
//
//   node tools/foxglove-check/check.mjs LOG.mcap [LOG2.mcap …] [--max-reported N] [--strict-layout]
//
// Exit status: 0 all checks passed, 1 a check failed, 2 bad usage or an unreadable file.

import { readFileSync } from "node:fs";
import { open } from "node:fs/promises";
import { createRequire } from "node:module";
import { McapIndexedReader } from "@mcap/core";
import * as zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";
import Ajv from "ajv";
import Ajv2019 from "ajv/dist/2019.js";
import Ajv2020 from "ajv/dist/2020.js";

const require = createRequire(import.meta.url);
// The package exports its schemas as CommonJS objects keyed by the name without `foxglove.`.
const official = require("@foxglove/schemas/jsonschema");
const versions = Object.fromEntries(
  ["@mcap/core", "@foxglove/schemas", "ajv", "@foxglove/wasm-lz4", "@foxglove/wasm-zstd"].map(
    // Read from the files: not every package exports its package.json.
    (p) => [p, JSON.parse(readFileSync(new URL(`./node_modules/${p}/package.json`, import.meta.url))).version],
  ),
);

const USAGE = "usage: check.mjs LOG.mcap [LOG.mcap …] [--max-reported N] [--strict-layout]";

/** One failure: where (channel, log time, JSON pointer) and why. */
class Failures {
  constructor(maxReported) {
    this.maxReported = maxReported;
    this.count = 0;
    this.perChannel = new Map();
  }
  add(topic, text) {
    this.count += 1;
    const n = (this.perChannel.get(topic) ?? 0) + 1;
    this.perChannel.set(topic, n);
    if (n <= this.maxReported) {
      console.log(`FAIL ${topic}: ${text}`);
    } else if (n === this.maxReported + 1) {
      console.log(`FAIL ${topic}: … further failures on this channel are counted, not shown`);
    }
  }
}

/** `sec.nsec` (and ns) of a bigint nanosecond time, as Foxglove shows log times. */
function fmtTime(ns) {
  const sec = ns / 1_000_000_000n;
  const nsec = ns % 1_000_000_000n;
  return `${sec}.${nsec.toString().padStart(9, "0")} s (${ns} ns)`;
}

/** An ajv instance for the draft a schema declares; the Foxglove files declare none (draft-07). */
function ajvFor(schema) {
  const draft = typeof schema.$schema === "string" ? schema.$schema : "";
  const opts = { allErrors: true, strict: true };
  if (draft.includes("2020-12")) return new Ajv2020(opts);
  if (draft.includes("2019-09")) return new Ajv2019(opts);
  return new Ajv(opts);
}

/** A copy of `schema` where every object that lists properties allows no others. */
function closed(schema) {
  if (Array.isArray(schema)) return schema.map(closed);
  if (schema === null || typeof schema !== "object") return schema;
  const out = {};
  for (const [k, v] of Object.entries(schema)) {
    out[k] = k === "properties" ? Object.fromEntries(Object.entries(v).map(([p, s]) => [p, closed(s)])) : closed(v);
  }
  if (schema.properties && !("additionalProperties" in schema)) out.additionalProperties = false;
  return out;
}

const escPtr = (s) => s.replaceAll("~", "~0").replaceAll("/", "~1");

/** The enum numbers (`oneOf` of `const`) of a schema node, sorted, or undefined. */
function consts(node) {
  const alts = node.oneOf ?? node.anyOf;
  if (!Array.isArray(alts) || !alts.every((a) => a && "const" in a)) return undefined;
  return alts.map((a) => a.const).sort((a, b) => a - b);
}

const typeOf = (node) => (node.type === undefined ? undefined : [node.type].flat().sort().join("|"));

/**
 * Differences between the object layout of the schema a log embeds (`got`) and the official one
 * (`want`): property names, required fields, types and enum numbers at every object and array
 * item, each named by its JSON pointer in the schema.
 */
function layoutDiff(got, want, ptr = "", out = [], notes = [], placeholders = []) {
  const at = ptr || "/";
  // A documented narrowing (FORMAT.md), a note rather than a failure unless --strict-layout:
  // an array the log never fills may describe its items by an empty `properties` placeholder;
  // the messages are then held to an empty array there.
  if (
    got && typeof got === "object" && got.properties && Object.keys(got.properties).length === 0 &&
    want.properties && Object.keys(want.properties).length > 0 && ptr.endsWith("/items")
  ) {
    notes.push(`${at}: items not described (placeholder); messages must leave this array empty`);
    placeholders.push(ptr.slice(0, -"/items".length));
    return { out, notes, placeholders };
  }
  if (!got || typeof got !== "object") {
    out.push(`${at}: embedded schema has no object here`);
    return out;
  }
  if (typeOf(got) !== typeOf(want)) {
    out.push(`${at}: type ${typeOf(got) ?? "(none)"}, official ${typeOf(want) ?? "(none)"}`);
  }
  const wc = consts(want);
  if (wc !== undefined && JSON.stringify(consts(got)) !== JSON.stringify(wc)) {
    out.push(`${at}: enum values ${JSON.stringify(consts(got))}, official ${JSON.stringify(wc)}`);
  }
  const wp = want.properties ?? {};
  const gp = got.properties ?? {};
  for (const p of Object.keys(wp)) {
    if (!(p in gp)) out.push(`${at}: property "${p}" missing (official has it)`);
    else layoutDiff(gp[p], wp[p], `${ptr}/properties/${escPtr(p)}`, out, notes, placeholders);
  }
  for (const p of Object.keys(gp)) {
    if (!(p in wp)) out.push(`${at}: property "${p}" is not in the official schema`);
  }
  const wr = [...(want.required ?? [])].sort();
  const gr = [...(got.required ?? [])].sort();
  if (JSON.stringify(wr) !== JSON.stringify(gr)) {
    const text = `${at}: required ${JSON.stringify(gr)}, official ${JSON.stringify(wr)}`;
    // Requiring more of the official properties is stricter, never incompatible: a note.
    const stricter = wr.every((r) => gr.includes(r)) && gr.every((r) => r in wp);
    (stricter ? notes : out).push(text);
  }
  if (want.items && typeof want.items === "object" && !Array.isArray(want.items)) {
    layoutDiff(got.items, want.items, `${ptr}/items`, out, notes, placeholders);
  }
  return { out, notes, placeholders };
}

/** `schema` with `maxItems: 0` on the array nodes at the given schema pointers. */
function emptied(schema, pointers) {
  const copy = structuredClone(schema);
  for (const ptr of pointers) {
    let node = copy;
    for (const part of ptr.split("/").slice(1)) node = node[part.replaceAll("~1", "/").replaceAll("~0", "~")];
    node.maxItems = 0;
  }
  return copy;
}

/** What ajv said, one string per error: JSON pointer of the field and the reason. */
function ajvErrors(errors) {
  const all = errors ?? [];
  // An enum (`oneOf` of `const`) that fails says so once, not once per allowed value.
  const oneOfAt = new Set(all.filter((e) => e.keyword === "oneOf").map((e) => e.instancePath));
  const shown = all.filter((e) => !(e.keyword === "const" && oneOfAt.has(e.instancePath)));
  return shown.map((e) => {
    const where = e.instancePath || "/";
    if (e.keyword === "maxItems" && e.params.limit === 0) {
      return `${where}: not empty, but the embedded schema does not describe its items`;
    }
    if (e.keyword === "additionalProperties") {
      return `${where}/${escPtr(e.params.additionalProperty)}: field not in the official schema`;
    }
    return `${where}: ${e.message}${e.params && "allowedValue" in e.params ? ` (${JSON.stringify(e.params.allowedValue)})` : ""}`;
  });
}

/** A @mcap/core readable over an open file. */
function fileReadable(handle, size) {
  return {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const buf = new Uint8Array(Number(length));
      const { bytesRead } = await handle.read(buf, 0, buf.length, Number(offset));
      if (bytesRead !== buf.length) {
        throw new Error(`short read at byte ${offset}: ${bytesRead} of ${length} bytes`);
      }
      return buf;
    },
  };
}

const decompressHandlers = {
  lz4: (buf, size) => lz4(buf, Number(size)),
  zstd: (buf, size) => zstd.decompress(buf, Number(size)),
};

/** Checks one log; returns its number of failures, or throws when it cannot be read at all. */
async function checkLog(path, maxReported, strictLayout) {
  const notes = new Set(); // narrowings, once per schema
  const handle = await open(path, "r");
  try {
    const { size } = await handle.stat();
    const reader = await McapIndexedReader.Initialize({
      readable: fileReadable(handle, size),
      decompressHandlers,
    });
    const fails = new Failures(maxReported);
    const compressions = [...new Set(reader.chunkIndexes.map((c) => c.compression || "none"))];
    console.log(`${path}: ${reader.channelsById.size} channels, ${reader.chunkIndexes.length} chunks (compression: ${compressions.join(", ") || "-"})`);

    // Per channel: official validators, or undefined for a channel that is not a foxglove.* type.
    const checks = new Map();
    for (const [id, ch] of reader.channelsById) {
      const schema = reader.schemasById.get(ch.schemaId);
      const name = schema?.name ?? "";
      const row = { topic: ch.topic, name, count: 0, invalid: 0, layout: "-" };
      checks.set(id, row);
      if (!name.startsWith("foxglove.")) continue;
      const want = official[name.slice("foxglove.".length)];
      if (!want || want.title !== name) {
        fails.add(ch.topic, `schema "${name}" is no Foxglove well-known schema (not in @foxglove/schemas ${versions["@foxglove/schemas"]})`);
        row.layout = "unknown";
        continue;
      }
      if (schema.encoding !== "jsonschema") fails.add(ch.topic, `schema encoding "${schema.encoding}", want "jsonschema"`);
      if (ch.messageEncoding !== "json") fails.add(ch.topic, `message encoding "${ch.messageEncoding}", want "json"`);
      let embedded;
      try {
        embedded = JSON.parse(new TextDecoder().decode(schema.data));
      } catch (e) {
        fails.add(ch.topic, `embedded schema "${name}" is not JSON: ${e.message}`);
      }
      let placeholders = [];
      if (embedded !== undefined) {
        const diff = layoutDiff(embedded, want);
        placeholders = diff.placeholders;
        if (strictLayout) diff.out.push(...diff.notes.splice(0));
        for (const d of diff.out) fails.add(ch.topic, `embedded schema ${name} differs from the official one at ${d}`);
        for (const n of diff.notes) notes.add(`${name} ${n}`);
        row.layout = diff.out.length ? "DIFFERS" : diff.notes.length ? `same (narrower: ${diff.notes.length} note(s))` : "same";
      }
      row.validate = ajvFor(want).compile(want);
      row.validateClosed = ajvFor(want).compile(closed(emptied(want, placeholders)));
    }

    let total = 0;
    for await (const msg of reader.readMessages()) {
      total += 1;
      const row = checks.get(msg.channelId);
      if (!row) continue; // @mcap/core refuses messages of unknown channels itself
      row.count += 1;
      if (!row.validate) continue;
      const where = `log time ${fmtTime(msg.logTime)}`;
      let value;
      try {
        value = JSON.parse(new TextDecoder("utf-8", { fatal: true }).decode(msg.data));
      } catch (e) {
        row.invalid += 1;
        fails.add(row.topic, `message at ${where} is not JSON: ${e.message}`);
        continue;
      }
      const errs = row.validate(value)
        ? row.validateClosed(value)
          ? []
          : ajvErrors(row.validateClosed.errors)
        : ajvErrors(row.validate.errors);
      if (errs.length) {
        row.invalid += 1;
        for (const e of errs) fails.add(row.topic, `message at ${where}: ${e}`);
      }
    }

    for (const n of notes) console.log(`note: embedded ${n}`);
    const foxglove = [...checks.values()].filter((r) => r.name.startsWith("foxglove."));
    if (foxglove.length === 0) fails.add("(log)", "no channel has a foxglove.* schema");
    for (const r of [...checks.values()].sort((a, b) => a.topic.localeCompare(b.topic))) {
      const verdict = r.validate ? `${r.count - r.invalid}/${r.count} valid, embedded schema ${r.layout}` : "not a Foxglove type, read only";
      console.log(`  ${r.topic.padEnd(28)} ${r.name.padEnd(28)} ${String(r.count).padStart(7)} msgs  ${verdict}`);
    }
    console.log(`${path}: ${total} messages, ${foxglove.length} foxglove.* channels, ${fails.count} failure(s)`);
    return fails.count;
  } finally {
    await handle.close();
  }
}

async function main(argv) {
  const logs = [];
  let maxReported = 20;
  let strictLayout = false;
  for (let i = 0; i < argv.length; i++) {
    if (argv[i] === "--max-reported") {
      maxReported = Number(argv[++i]);
      if (!Number.isInteger(maxReported) || maxReported < 0) {
        console.error(`--max-reported wants a whole number, got ${JSON.stringify(argv[i])}\n${USAGE}`);
        return 2;
      }
    } else if (argv[i] === "--strict-layout") {
      strictLayout = true;
    } else if (argv[i] === "-h" || argv[i] === "--help") {
      console.log(USAGE);
      return 0;
    } else if (argv[i].startsWith("-")) {
      console.error(`unknown option ${argv[i]}\n${USAGE}`);
      return 2;
    } else logs.push(argv[i]);
  }
  if (logs.length === 0) {
    console.error(USAGE);
    return 2;
  }
  await Promise.all([zstd.isLoaded, lz4.isLoaded]);
  console.log(`foxglove-check: ${Object.entries(versions).map(([p, v]) => `${p} ${v}`).join(", ")}`);
  let failed = 0;
  for (const log of logs) {
    try {
      failed += await checkLog(log, maxReported, strictLayout);
    } catch (e) {
      console.error(`${log}: cannot read: ${e.message}`);
      return 2;
    }
  }
  console.log(failed ? `foxglove-check: ${failed} check(s) failed` : "foxglove-check: all checks passed");
  return failed ? 1 : 0;
}

process.exitCode = await main(process.argv.slice(2));
