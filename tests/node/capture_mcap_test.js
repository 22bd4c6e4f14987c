// Issue 17: refmap-capture --to-mcap against the MCAP reference reader, the unmodified npm package
// @mcap/core. refmap-capture records 60 multi-echo (ME) scans of a real refmap-sim over loopback
// (corridor-glass), the capture becomes an MCAP file (--to-mcap), and so does
// the shared real .ubh recording when ../shared is there; the test reads each with
// the stream reader (every record, chunk CRCs) and the indexed reader (summary, statistics,
// schemas, channels, messages by index), validates every message against its Foxglove schema,
// and compares every scan, echo by echo, with the capture as refmap-scip-dump --json decodes it
// (millimetres, error codes, the sensor's step geometry from the UTM-30LX-EW's spec).
//
//   node capture_mcap_test.js BIN_DIR WORK_DIR SHARED_DIR     ($REFMAP_SHARED, if set, wins)
'use strict';
const {sleep} = require('./refmapd_run');
const assert = require('assert/strict');
const fs = require('fs');
const path = require('path');
const {execFileSync, spawnSync} = require('child_process');
const {McapStreamReader, McapIndexedReader} = require('@mcap/core');
const Ajv = require('ajv');
const foxgloveSchemas = require('@foxglove/schemas/jsonschema');

const [binDir, workDir, sharedArg] = process.argv.slice(2);
const sharedDir =
    process.env.REFMAP_SHARED || sharedArg;  // $REFMAP_SHARED overrides, as for the C++ tests
if (!binDir || !workDir || !sharedDir) {
  console.error('usage: node capture_mcap_test.js BIN_DIR WORK_DIR SHARED_DIR');
  process.exit(2);
}
const ubh = path.join(sharedDir, 'captures', 'utm-30lx-ew-me-52scans.ubh');
const SCENE = path.join(__dirname, '..', '..', 'config', 'scenes', 'corridor-glass.yaml');
const SIM_SCANS = 60;

// Every topic refmapd records, so the file opens like a refmapd recording; only the scans and
// the laser's frame carry messages (a capture has no map).
const TOPICS =
    ['/map', '/objects', '/scan/echo0', '/scan/echo1', '/scan/echo2', '/tf', '/trajectory'];
// UTM-30LX-EW (PP): 1440 steps a turn, step 540 straight ahead.
const ARES = 1440, AFRT = 540;

// refmap-sim on a free port, dropping the link after SIM_SCANS scans; refmap-capture records
// until then (--stop-on-disconnect).
async function simCapture(refcap) {
  const portFile = path.join(workDir, 'sim.port');
  fs.rmSync(portFile, {force: true});
  const {spawn} = require('child_process');
  const sim = spawn(
      path.join(binDir, 'refmap-sim'),
      [
        '--scene', SCENE, '--listen', '127.0.0.1:0', '--port-file', portFile, '--speed', '0',
        '--drop-after', String(SIM_SCANS), '--quiet'
      ],
      {stdio: 'inherit'});
  try {
    for (let i = 0; i < 200 && !fs.existsSync(portFile); ++i) await sleep(50);
    const port = fs.readFileSync(portFile, 'utf8').trim();
    execFileSync(
        path.join(binDir, 'refmap-capture'),
        [
          '--scanner', `127.0.0.1:${port}`, '--command', 'ME0000108001000', '--stop-on-disconnect',
          '--duration', '60', refcap
        ],
        {stdio: 'inherit'});
  } finally {
    sim.kill('SIGTERM');
  }
}

async function main() {
  fs.mkdirSync(workDir, {recursive: true});
  const refcap = path.join(workDir, 'sim.refcap');
  await simCapture(refcap);
  // (These first 60 scans have one echo a beam: /scan/echo1 and echo2 are checked to be empty.)
  await checkConversion(refcap, path.join(workDir, 'sim.mcap'), SIM_SCANS);
  if (fs.existsSync(ubh)) {
    const real = path.join(workDir, 'real.refcap');
    execFileSync(
        path.join(binDir, 'refmap-capture'), ['--from-ubh', ubh, real], {stdio: 'inherit'});
    await checkConversion(real, path.join(workDir, 'real.mcap'), 52);
  } else {
    console.log(
        `capture_mcap_test: ${ubh} is not there (../shared): the real recording is not converted`);
  }

  console.log('capture_mcap_test: ok');
}

// Converts `refcap` to `mcap` and checks the file; returns the number of second echoes seen.
async function checkConversion(refcap, mcap, expectedScans) {
  fs.rmSync(mcap, {force: true});
  execFileSync(
      path.join(binDir, 'refmap-capture'), ['--to-mcap', mcap, refcap], {stdio: 'inherit'});

  // A bad input is refused, and no output is left behind.
  const bogus = path.join(workDir, 'bogus.refcap'), none = path.join(workDir, 'none.mcap');
  fs.writeFileSync(bogus, 'not a capture\n');
  const refused = spawnSync(
      path.join(binDir, 'refmap-capture'), ['--to-mcap', none, bogus], {encoding: 'utf8'});
  assert.equal(refused.status, 1, refused.stderr);
  assert.match(refused.stderr, /no decodable scan/);
  assert.ok(!fs.existsSync(none), 'no MCAP file from an undecodable capture');

  // The independent decode: refmap-scip-dump's JSON of the same capture, scan replies only.
  const dump = execFileSync(
      path.join(binDir, 'refmap-scip-dump'), ['--json', refcap],
      {encoding: 'utf8', maxBuffer: 1 << 28});
  const scans =
      dump.split('\n').filter((l) => l).map((l) => JSON.parse(l)).filter((r) => r.ranges_mm);
  assert.ok(
      scans.length >= expectedScans - 1 && scans.length <= expectedScans,
      `${scans.length} scan replies in ${refcap}`);

  const bytes = fs.readFileSync(mcap);
  const stream = new McapStreamReader({includeChunks: true, validateCrcs: true});
  stream.append(bytes);
  const counts = {};
  for (let r; (r = stream.nextRecord());) counts[r.type] = (counts[r.type] || 0) + 1;
  assert.ok(stream.done(), 'the stream reader reached the end magic');
  for (const type of
           ['Header', 'Schema', 'Channel', 'Message', 'Chunk', 'MessageIndex', 'DataEnd',
            'Statistics', 'ChunkIndex', 'SummaryOffset', 'Footer']) {
    assert.ok(counts[type] > 0, `a ${type} record (${JSON.stringify(counts)})`);
  }

  const indexed = await McapIndexedReader.Initialize({
    readable: {
      size: async () => BigInt(bytes.length),
      read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
    },
  });
  assert.match(indexed.header.library, /^refmap-capture \d+\.\d+\.\d+ /);
  const ajv = new Ajv({strict: false, allErrors: true});
  const validators = new Map();
  for (const schema of indexed.schemasById.values()) {
    assert.equal(schema.encoding, 'jsonschema');
    const text = Buffer.from(schema.data).toString('utf8');
    assert.deepEqual(
        JSON.parse(text), foxgloveSchemas[schema.name.replace('foxglove.', '')], schema.name);
    validators.set(schema.id, ajv.compile(JSON.parse(text)));
  }
  assert.deepEqual([...indexed.channelsById.values()].map((c) => c.topic).sort(), TOPICS);

  const byTopic = {};
  for await (const m of indexed.readMessages()) {
    const channel = indexed.channelsById.get(m.channelId);
    const message = JSON.parse(Buffer.from(m.data).toString('utf8'));
    const validate = validators.get(channel.schemaId);
    assert.ok(validate(message), `${channel.topic}: ${JSON.stringify(validate.errors)}`);
    (byTopic[channel.topic] ??= []).push({logTime: m.logTime, message});
  }
  assert.equal(Number(indexed.statistics.messageCount), counts.Message);
  for (const topic of ['/map', '/trajectory', '/objects'])
    assert.ok(!byTopic[topic], `${topic} is empty`);
  assert.equal(byTopic['/tf'].length, 1);
  assert.equal(byTopic['/tf'][0].message.parent_frame_id, 'base_link');
  assert.equal(byTopic['/tf'][0].message.child_frame_id, 'laser');

  // Every scan, every echo: the k-th echo of a beam is the k-th value the sensor sent that is
  // no error code (refmapd numbers echoes so), in metres; the beam angles from the step geometry.
  for (let echo = 0; echo < 3; ++echo)
    assert.equal(byTopic[`/scan/echo${echo}`].length, scans.length);
  let compared = 0, secondEchoes = 0;
  scans.forEach((reply, i) => {
    const centre = reply.first_step + (reply.cluster - 1) / 2;
    for (let echo = 0; echo < 3; ++echo) {
      const {logTime, message} = byTopic[`/scan/echo${echo}`][i];
      assert.equal(
          logTime, BigInt(reply.host_time_ns), `scan ${i}: log time = the capture's receive time`);
      assert.equal(message.frame_id, 'laser');
      assert.ok(
          Math.abs(message.start_angle - ((centre - AFRT) * 2 * Math.PI) / ARES) < 1e-6,
          `scan ${i} start angle`);
      const last = centre + (reply.ranges_mm.length - 1) * reply.cluster;
      assert.ok(
          Math.abs(message.end_angle - ((last - AFRT) * 2 * Math.PI) / ARES) < 1e-5,
          `scan ${i} end angle`);
      assert.equal(message.ranges.length, reply.ranges_mm.length);
      reply.ranges_mm.forEach((values, b) => {
        const valid =
            values.map((v, k) => [v, reply.intensities[b][k]]).filter(([v]) => v !== null);
        const expected = echo < valid.length ? valid[echo] : [0, 0];
        // float32 metres: ~1e-7 relative
        assert.ok(
            Math.abs(message.ranges[b] - expected[0] / 1000) <=
                1e-6 * Math.max(1, expected[0] / 1000),
            `scan ${i} beam ${b} echo ${echo}: ${message.ranges[b]} vs ${expected[0]} mm`);
        assert.equal(
            message.intensities[b], expected[1], `scan ${i} beam ${b} echo ${echo} intensity`);
        if (echo === 1 && expected[0] > 0) secondEchoes++;
        compared++;
      });
    }
  });
  console.log(
      `capture_mcap_test: ${path.basename(refcap)}: ${scans.length} scans, ${
          compared} beam echoes compared ` +
      `(${secondEchoes} second echoes), ${counts.Message} messages in ${counts.Chunk} chunks`);
  return secondEchoes;
}

main().catch((e) => {
  console.error(`capture_mcap_test: FAILED: ${e.stack || e}`);
  process.exit(1);
});
