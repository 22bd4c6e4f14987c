// Issue 17: refmapd's Foxglove WebSocket protocol against the protocol's reference client, the
// unmodified npm package @foxglove/ws-protocol (FoxgloveClient over the `ws` package). A real
// refmapd maps a bundled scene from refmap-sim on loopback; the client connects, lists the
// channels (their schemas must be @foxglove/schemas' own), subscribes to all of them, validates
// every message against its schema (ajv) and, once the run is finished, checks the map, the
// trajectory, the robot's pose and the objects against what refmapd reports over HTTP.
//
//   node foxglove_client_test.js BIN_DIR WORK_DIR
"use strict";
const assert = require("assert/strict");
const path = require("path");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const Ajv = require("ajv");
const foxgloveSchemas = require("@foxglove/schemas/jsonschema");
const { waitFor, get, getJson, parsePgm, startRun } = require("./refmapd_run");

const [binDir, workDir] = process.argv.slice(2);
if (!binDir || !workDir) {
  console.error("usage: node foxglove_client_test.js BIN_DIR WORK_DIR");
  process.exit(2);
}

const EXPECTED_2D = {
  "/map": "foxglove.Grid",
  "/scan/echo0": "foxglove.LaserScan",
  "/scan/echo1": "foxglove.LaserScan",
  "/scan/echo2": "foxglove.LaserScan",
  "/tf": "foxglove.FrameTransform",
  "/trajectory": "foxglove.PosesInFrame",
  "/objects": "foxglove.SceneUpdate",
};

// One FoxgloveClient session: channels by topic, decoded messages by topic, schema checks.
class Session {
  constructor(port, target) {
    this.ws = new WebSocket(`ws://127.0.0.1:${port}${target}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
    this.client = new FoxgloveClient({ ws: this.ws });
    this.channels = null;
    this.serverInfo = null;
    this.statuses = [];
    this.messages = {};  // topic -> [{timestamp, message}]
    this.bySubscription = new Map();
    this.validators = new Map();
    this.client.on("serverInfo", (info) => { this.serverInfo = info; });
    this.client.on("status", (s) => this.statuses.push(s));
    this.client.on("error", (e) => { this.error = e; });
    this.client.on("advertise", (channels) => { this.channels = channels; });
    this.client.on("message", ({ subscriptionId, timestamp, data }) => {
      const channel = this.bySubscription.get(subscriptionId);
      assert.ok(channel, `message for unknown subscription ${subscriptionId}`);
      const text = Buffer.from(data.buffer, data.byteOffset, data.byteLength).toString("utf8");
      const message = JSON.parse(text);
      const validate = this.validators.get(channel.id);
      assert.ok(validate(message), `${channel.topic}: not a valid ${channel.schemaName}: ${JSON.stringify(validate.errors)}`);
      (this.messages[channel.topic] ??= []).push({ timestamp, message });
    });
  }

  async ready() {
    await waitFor("serverInfo and advertise", 20, () => (this.error ? Promise.reject(this.error) : this.serverInfo && this.channels));
    assert.equal(this.ws.protocol, "foxglove.websocket.v1");
  }

  subscribeAll() {
    const ajv = new Ajv({ strict: false, allErrors: true });
    for (const channel of this.channels) {
      this.validators.set(channel.id, ajv.compile(JSON.parse(channel.schema)));
      this.bySubscription.set(this.client.subscribe(channel.id), channel);
    }
  }

  latest(topic) {
    const list = this.messages[topic];
    return list && list.length ? list[list.length - 1] : null;
  }

  close() {
    this.client.close();
  }
}

function yawOf(q) {
  assert.ok(Math.abs(q.x) < 1e-12 && Math.abs(q.y) < 1e-12, "a 2D pose rotates about z only");
  return 2 * Math.atan2(q.z, q.w);
}

function angleDiff(a, b) {
  return Math.abs(Math.atan2(Math.sin(a - b), Math.cos(a - b)));
}

function checkChannels(session) {
  const topics = Object.fromEntries(session.channels.map((c) => [c.topic, c]));
  assert.deepEqual(Object.keys(topics).sort(), Object.keys(EXPECTED_2D).sort(), "the 2D run's channels");
  for (const [topic, schemaName] of Object.entries(EXPECTED_2D)) {
    const c = topics[topic];
    assert.equal(c.schemaName, schemaName, topic);
    assert.equal(c.encoding, "json", topic);
    assert.equal(c.schemaEncoding, "jsonschema", topic);
    // Foxglove's own schema text, as the npm package @foxglove/schemas has it.
    const name = schemaName.replace("foxglove.", "");
    assert.deepEqual(JSON.parse(c.schema), foxgloveSchemas[name], `${topic}: the schema of @foxglove/schemas`);
  }
}

// The Grid against map.pgm + map.yaml: same size, resolution, origin and every cell.
function checkGrid(grid, pgm, yaml) {
  assert.equal(grid.frame_id, "map");
  assert.equal(grid.column_count, pgm.width);
  assert.equal(grid.cell_stride, 1);
  assert.equal(grid.row_stride, pgm.width);
  assert.deepEqual(grid.fields, [{ name: "occupancy", offset: 0, type: 2 }]);
  const resolution = Number(/resolution:\s*([0-9.eE+-]+)/.exec(yaml)[1]);
  const origin = /origin:\s*\[\s*([^,\]]+),\s*([^,\]]+)/.exec(yaml).slice(1, 3).map(Number);
  assert.ok(Math.abs(grid.cell_size.x - resolution) < 1e-6 && Math.abs(grid.cell_size.y - resolution) < 1e-6);
  assert.ok(Math.abs(grid.pose.position.x - origin[0]) < 1e-4 && Math.abs(grid.pose.position.y - origin[1]) < 1e-4,
            `grid origin ${JSON.stringify(grid.pose.position)} vs map.yaml ${origin}`);
  const cells = Buffer.from(grid.data, "base64");
  assert.equal(cells.length, pgm.width * pgm.height);
  const expected = { 254: 0, 0: 100, 205: -1 };  // PGM free / occupied / unknown
  let occupied = 0;
  for (let row = 0; row < pgm.height; ++row) {
    for (let col = 0; col < pgm.width; ++col) {
      // Grid row 0 is the lowest y; PGM's first row is the highest.
      const value = cells.readInt8(row * pgm.width + col);
      const pixel = pgm.pixels[(pgm.height - 1 - row) * pgm.width + col];
      if (value !== expected[pixel]) assert.fail(`cell (${col}, ${row}): grid ${value}, PGM ${pixel}`);
      if (value === 100) occupied++;
    }
  }
  assert.ok(occupied > 100, `the map has walls (${occupied} occupied cells)`);
  return occupied;
}

function checkScan(session, scanDoc) {
  const echo0 = session.messages["/scan/echo0"];
  assert.ok(echo0 && echo0.length > 0, "scans on /scan/echo0");
  const { message } = echo0[echo0.length - 1];
  assert.equal(message.frame_id, "laser");
  assert.equal(message.ranges.length, scanDoc.beam_count);
  assert.equal(message.intensities.length, scanDoc.beam_count);
  assert.ok(Math.abs(message.start_angle - scanDoc.angle_min) < 1e-5);
  const step = (message.end_angle - message.start_angle) / (message.ranges.length - 1);
  assert.ok(Math.abs(step - scanDoc.angle_increment) < 1e-7, `angle step ${step} vs ${scanDoc.angle_increment}`);
  const hits = message.ranges.filter((r) => r > 0);
  assert.ok(hits.length > message.ranges.length / 2, `most beams have a first echo (${hits.length})`);
  assert.ok(hits.every((r) => r >= 0.02 && r <= 60.0), "ranges within the UTM-30LX-EW's reach");
  assert.ok(message.intensities.some((i) => i > 0), "intensities");
  // Every echo has a channel: later echoes are rarer than first ones but are there in a scene with glass.
  const later = ["/scan/echo1", "/scan/echo2"].map((t) => session.messages[t] || []);
  assert.ok(later[0].length > 0, "scans on /scan/echo1");
}

async function main() {
  const run = await startRun({ binDir, workDir, scene: "office-mirror", speed: 4 });
  const { port } = run;
  try {
    // Live: while refmapd maps.
    const live = new Session(port, "/foxglove");
    await live.ready();
    assert.equal(live.serverInfo.name, "refmapd");
    checkChannels(live);
    live.subscribeAll();
    await waitFor("live map, scans, poses", 60, () =>
      ["/map", "/scan/echo0", "/tf", "/trajectory"].every((t) => live.latest(t)));
    const scanDoc = await getJson(port, "/api/v1/scan");
    checkScan(live, scanDoc);
    const tfs = live.messages["/tf"].map((m) => m.message);
    assert.ok(tfs.some((t) => t.parent_frame_id === "map" && t.child_frame_id === "base_link"));
    assert.ok(tfs.some((t) => t.parent_frame_id === "base_link" && t.child_frame_id === "laser"));

    // The same protocol at "/" when the subprotocol is offered.
    const root = new Session(port, "/");
    await root.ready();
    root.close();

    // Finished: the final map is served; a new client gets each channel's state on subscribing.
    await waitFor("the run to finish", 240, async () => (await getJson(port, "/api/v1/status")).finished === true);
    const late = new Session(port, "/foxglove");
    await late.ready();
    late.subscribeAll();
    await waitFor("the final map, trajectory, pose and objects", 20, () =>
      ["/map", "/tf", "/trajectory", "/objects"].every((t) => late.latest(t)));

    const pgm = parsePgm((await get(port, "/api/v1/map.pgm")).body);
    const yaml = (await get(port, "/api/v1/map.yaml")).body.toString();
    // The publisher sends a map snapshot on its next tick after the server encodes it, so the
    // grid a client was handed on subscribing may be one publication older than the PGM just
    // fetched; the finished map no longer changes, so the grid must equal it within a few ticks.
    let occupied;
    let mismatch;
    const matched = await waitFor("the final grid on /map", 10, () => {
      try {
        occupied = checkGrid(late.latest("/map").message, pgm, yaml);
        return true;
      } catch (e) {
        mismatch = e;
        return false;
      }
    }).catch(() => false);
    if (!matched) throw mismatch;

    // The trajectory: every pose of GET /api/v1/trajectory, in order. As with the grid, the
    // trajectory a client was handed on subscribing may be one publication older than the final
    // one (the last scans' poses not in it yet): it must reach the final length within a few
    // ticks, then match pose for pose.
    const trajectory = (await getJson(port, "/api/v1/trajectory")).poses;
    await waitFor("the final trajectory on /trajectory", 10, () =>
      late.latest("/trajectory").message.poses.length === trajectory.length).catch(() => {});
    const poses = late.latest("/trajectory").message;
    assert.equal(poses.frame_id, "map");
    assert.equal(poses.poses.length, trajectory.length, "one pose per processed scan");
    trajectory.forEach((p, i) => {
      const q = poses.poses[i];
      assert.ok(Math.abs(q.position.x - p.x) < 1e-6 && Math.abs(q.position.y - p.y) < 1e-6 &&
                angleDiff(yawOf(q.orientation), p.yaw) < 1e-6, `pose ${i}`);
    });

    // The robot: the status' pose (the last processed scan's).
    const status = await getJson(port, "/api/v1/status");
    const robot = late.messages["/tf"].map((m) => m.message).find((t) => t.child_frame_id === "base_link");
    assert.ok(robot, "map -> base_link kept for late subscribers");
    assert.ok(Math.abs(robot.translation.x - status.pose.x) < 1e-6 && Math.abs(robot.translation.y - status.pose.y) < 1e-6 &&
              angleDiff(yawOf(robot.rotation), status.pose.yaw) < 1e-6,
              `tf ${JSON.stringify(robot.translation)} vs status pose ${JSON.stringify(status.pose)}`);

    // The objects: one entity per mirror / glass of GET /api/v1/objects, coloured by kind.
    const objects = (await getJson(port, "/api/v1/objects")).objects;
    const scene = late.latest("/objects").message;
    assert.deepEqual(scene.deletions.map((d) => d.type), [1], "replaces what was drawn before");
    assert.equal(scene.entities.length, objects.length);
    assert.ok(objects.some((o) => o.kind === "mirror"), "office-mirror's mirror was found");
    for (const o of objects) {
      const e = scene.entities.find((x) => x.id === `object-${o.id}`);
      assert.ok(e, `entity of object ${o.id}`);
      const meta = Object.fromEntries(e.metadata.map((m) => [m.key, m.value]));
      assert.equal(meta.kind, o.kind);
      assert.ok(Math.abs(Number(meta.length_m) - o.length_m) < 1e-6);
      for (const vote of Object.keys(o.votes)) assert.equal(meta[`vote.${vote}`], o.votes[vote].vote, vote);
      const [a, b] = e.lines[0].points;
      assert.ok(Math.abs(a.x - o.a[0]) < 1e-6 && Math.abs(b.y - o.b[1]) < 1e-6, "segment end points");
      assert.equal(e.lines[0].color.r > e.lines[0].color.b, o.kind === "mirror", "mirrors red, glass cyan");
      assert.ok(e.texts[0].text.startsWith(o.kind), "labelled with its kind");
    }
    late.close();
    live.close();
    assert.deepEqual(live.statuses.filter((s) => s.level === 2), [], "no error status");
    const exit = await run.stop();
    assert.equal(exit.code, 0, `refmapd exit ${JSON.stringify(exit)}`);
    console.log(`foxglove_client_test: ok: ${live.channels.length} channels, ` +
                `${Object.values(live.messages).reduce((n, l) => n + l.length, 0)} live messages schema-valid, ` +
                `final grid ${pgm.width}x${pgm.height} (${occupied} occupied) = map.pgm, ` +
                `${trajectory.length} poses, ${objects.length} objects`);
  } catch (e) {
    await run.stop();
    console.error(run.output().split("\n").slice(-30).join("\n"));
    throw e;
  }
}

main().catch((e) => {
  console.error(`foxglove_client_test: FAILED: ${e.stack || e}`);
  process.exit(1);
});
