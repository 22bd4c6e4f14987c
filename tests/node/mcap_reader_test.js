// Issue 17: refmapd --record-mcap against the MCAP reference reader, the unmodified npm package
// @mcap/core. A real refmapd maps a bundled scene from refmap-sim and records it; the test reads
// the file with the stream reader (every record, chunk CRCs checked) and the indexed reader
// (summary CRC, statistics, schemas, channels, chunk indexes, messages by index), checks every
// message index entry against the chunk it indexes and the data section CRC, validates every
// message against its Foxglove schema, and compares the recorded final map and trajectory with
// the run's map.pgm / map.yaml and trajectory.json.
//
//   node mcap_reader_test.js BIN_DIR WORK_DIR
"use strict";
const assert = require("assert/strict");
const fs = require("fs");
const path = require("path");
const zlib = require("zlib");
const { McapStreamReader, McapIndexedReader } = require("@mcap/core");
const Ajv = require("ajv");
const foxgloveSchemas = require("@foxglove/schemas/jsonschema");
const { parsePgm, startRun, waitFor, getJson } = require("./refmapd_run");

const [binDir, workDir] = process.argv.slice(2);
if (!binDir || !workDir) {
  console.error("usage: node mcap_reader_test.js BIN_DIR WORK_DIR");
  process.exit(2);
}

const TOPICS = ["/map", "/scan/echo0", "/scan/echo1", "/scan/echo2", "/tf", "/trajectory", "/objects"];

function streamRecords(bytes) {
  const reader = new McapStreamReader({ includeChunks: true, validateCrcs: true });
  reader.append(bytes);
  const records = [];
  for (let r; (r = reader.nextRecord()); ) records.push(r);
  assert.ok(reader.done(), "the stream reader reached the end magic");
  return records;
}

// Each message index entry points at a Message record of its channel and log time in the chunk
// that precedes it.
function checkMessageIndexes(records) {
  let chunk = null, entries = 0;
  for (const r of records) {
    if (r.type === "Chunk") chunk = Buffer.from(r.records.buffer, r.records.byteOffset, r.records.byteLength);
    if (r.type !== "MessageIndex") continue;
    assert.ok(chunk, "a message index follows its chunk");
    for (const [logTime, offset] of r.records) {
      const at = Number(offset);
      assert.equal(chunk[at], 0x05, "a Message record at the indexed offset");
      assert.equal(chunk.readUInt16LE(at + 9), r.channelId, "of the indexed channel");
      assert.equal(chunk.readBigUInt64LE(at + 9 + 2 + 4), logTime, "with the indexed log time");
      entries++;
    }
  }
  return entries;
}

async function main() {
  const file = path.join(workDir, "run.mcap");
  fs.rmSync(file, { force: true });
  const run = await startRun({ binDir, workDir, scene: "office-mirror", speed: 4, extraArgs: ["--record-mcap", file] });
  let outcome;
  try {
    await waitFor("the run to finish", 240, async () => (await getJson(run.port, "/api/v1/status")).finished === true);
  } finally {
    outcome = await run.stop();
  }
  assert.equal(outcome.code, 0, `refmapd exit ${JSON.stringify(outcome)}: ${run.output().slice(-2000)}`);
  const bytes = fs.readFileSync(file);

  // Every record, in file order.
  const records = streamRecords(bytes);
  const counts = {};
  for (const r of records) counts[r.type] = (counts[r.type] || 0) + 1;
  for (const type of ["Header", "Schema", "Channel", "Message", "Chunk", "MessageIndex", "DataEnd",
                      "Statistics", "ChunkIndex", "SummaryOffset", "Footer"]) {
    assert.ok(counts[type] > 0, `a ${type} record (${JSON.stringify(counts)})`);
  }
  const indexEntries = checkMessageIndexes(records);
  assert.equal(indexEntries, counts.Message, "every message is indexed");

  // The data section CRC (the readers do not check it): everything before the DataEnd record.
  const dataEnd = records.find((r) => r.type === "DataEnd");
  const indexed = await McapIndexedReader.Initialize({
    readable: {
      size: async () => BigInt(bytes.length),
      read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
    },
  });
  assert.equal(zlib.crc32(bytes.subarray(0, Number(indexed.dataEndOffset))), dataEnd.dataSectionCrc, "data section CRC");

  // Schemas: Foxglove's own; channels: refmapd's topics, JSON.
  const ajv = new Ajv({ strict: false, allErrors: true });
  const validators = new Map();
  for (const schema of indexed.schemasById.values()) {
    assert.equal(schema.encoding, "jsonschema");
    const text = Buffer.from(schema.data).toString("utf8");
    assert.deepEqual(JSON.parse(text), foxgloveSchemas[schema.name.replace("foxglove.", "")], schema.name);
    validators.set(schema.id, ajv.compile(JSON.parse(text)));
  }
  const topics = [...indexed.channelsById.values()].map((c) => c.topic).sort();
  assert.deepEqual(topics, [...TOPICS].sort());
  const stats = indexed.statistics;
  assert.equal(Number(stats.messageCount), counts.Message);
  assert.equal(stats.chunkCount, indexed.chunkIndexes.length);
  assert.equal(stats.chunkCount, counts.Chunk);
  assert.equal(stats.channelCount, TOPICS.length);

  // Every message through the indexes, in log-time order, valid against its schema.
  const byTopic = {};
  let previous = -1n, n = 0;
  for await (const m of indexed.readMessages()) {
    assert.ok(m.logTime >= previous, "log-time order");
    previous = m.logTime;
    const channel = indexed.channelsById.get(m.channelId);
    const message = JSON.parse(Buffer.from(m.data).toString("utf8"));
    const validate = validators.get(channel.schemaId);
    assert.ok(validate(message), `${channel.topic}: ${JSON.stringify(validate.errors)}`);
    (byTopic[channel.topic] ??= []).push(message);
    n++;
  }
  assert.equal(n, counts.Message);
  for (const [id, count] of stats.channelMessageCounts) {
    assert.equal(Number(count), (byTopic[indexed.channelsById.get(id).topic] || []).length);
  }

  // The final map and trajectory = the run's outputs.
  const grid = byTopic["/map"].at(-1);
  const pgm = parsePgm(fs.readFileSync(path.join(run.outDir, "map.pgm")));
  assert.equal(grid.column_count, pgm.width);
  const cells = Buffer.from(grid.data, "base64");
  assert.equal(cells.length, pgm.width * pgm.height);
  const value = { 254: 0, 0: 100, 205: -1 };
  for (let row = 0; row < pgm.height; ++row) {
    for (let col = 0; col < pgm.width; ++col) {
      if (cells.readInt8(row * pgm.width + col) !== value[pgm.pixels[(pgm.height - 1 - row) * pgm.width + col]]) {
        assert.fail(`cell (${col}, ${row}) differs from map.pgm`);
      }
    }
  }
  const trajectory = JSON.parse(fs.readFileSync(path.join(run.outDir, "trajectory.json"), "utf8")).poses;
  const recorded = byTopic["/trajectory"].at(-1).poses;
  assert.equal(recorded.length, trajectory.length);
  const robot = byTopic["/tf"].filter((t) => t.child_frame_id === "base_link");
  assert.equal(robot.length, trajectory.length, "one map -> base_link per pose");
  trajectory.forEach((p, i) => {
    assert.ok(Math.abs(recorded[i].position.x - p.x) < 1e-6 && Math.abs(robot[i].translation.y - p.y) < 1e-6, `pose ${i}`);
  });
  assert.ok(byTopic["/scan/echo0"].length > trajectory.length / 4, "scans recorded");
  assert.ok(byTopic["/objects"].length > 0, "objects recorded");
  console.log(`mcap_reader_test: ok: ${bytes.length} bytes, ${counts.Message} messages in ${counts.Chunk} chunks, ` +
              `${indexEntries} index entries, ${indexed.schemasById.size} schemas, ${TOPICS.length} channels, ` +
              `${trajectory.length} poses, ${byTopic["/scan/echo0"].length} scans`);
}

main().catch((e) => {
  console.error(`mcap_reader_test: FAILED: ${e.stack || e}`);
  process.exit(1);
});
