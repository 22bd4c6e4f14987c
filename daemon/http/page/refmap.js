// refmapd's live page (docs/page.md): the map, the robot and its path, the current scan, mirrors
// and glass, drawn on a canvas from the /api/v1/live WebSocket (the map as changed tiles, the
// status once a second: ?map=tiles&status=1). Plain JavaScript, no library.
"use strict";

const KIND_COLOURS = { mirror: "#e61a1a", glass: "#00bfe6" };
const OTHER_COLOUR = "#999999";
const canvas = document.getElementById("map");
const ctx = canvas.getContext("2d");

const state = {
  map: null,       // {image (a canvas), width, height, resolution, origin: [x, y], version}
  path: [],        // [[x, y], ...]
  robot: null,     // {x, y, yaw}
  scan: null,      // {pose, points}
  objects: [],
};

// World (m) -> canvas pixels: the map image scaled to fit the canvas, north up.
function view() {
  const m = state.map;
  if (!m) return null;
  const scale = Math.min(canvas.width / m.width, canvas.height / m.height);
  const ox = (canvas.width - m.width * scale) / 2, oy = (canvas.height - m.height * scale) / 2;
  const px = scale / m.resolution;  // canvas pixels per metre
  return {
    scale, ox, oy, px,
    x: (wx) => ox + (wx - m.origin[0]) * px,
    y: (wy) => oy + m.height * scale - (wy - m.origin[1]) * px,
  };
}

function draw() {
  ctx.fillStyle = "#cdcdcd";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  const v = view();
  if (!v) return;
  const m = state.map;
  // Where a map cell lands on the screen, for tools and tests that read the page
  // (tests/node/page_test.js): the canvas' box, its pixels per CSS pixel, the image's offset
  // and canvas pixels per cell.
  const box = canvas.getBoundingClientRect();
  canvas.dataset.view = JSON.stringify({ left: box.left + window.scrollX, top: box.top + window.scrollY,
                                         css_per_px: box.width / canvas.width, ox: v.ox, oy: v.oy,
                                         px_per_cell: v.scale, map_width: m.width, map_height: m.height,
                                         map_version: m.version });
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(m.image, v.ox, v.oy, m.width * v.scale, m.height * v.scale);

  if (state.path.length > 1) {
    ctx.strokeStyle = "#1565c0";
    ctx.lineWidth = 2;
    ctx.beginPath();
    state.path.forEach(([x, y], i) => (i ? ctx.lineTo(v.x(x), v.y(y)) : ctx.moveTo(v.x(x), v.y(y))));
    ctx.stroke();
  }
  if (state.scan && state.scan.pose) {
    const { x, y, yaw } = state.scan.pose, c = Math.cos(yaw), s = Math.sin(yaw);
    ctx.fillStyle = "#43a047";
    for (const [sx, sy, , label] of state.scan.points) {
      if (label === "affected") continue;
      ctx.fillRect(v.x(x + c * sx - s * sy) - 1, v.y(y + s * sx + c * sy) - 1, 2, 2);
    }
  }
  for (const o of state.objects) {
    if (!o.a || !o.b) continue;
    const colour = KIND_COLOURS[o.kind] || OTHER_COLOUR;
    ctx.strokeStyle = colour;
    ctx.lineWidth = 5;
    ctx.beginPath();
    ctx.moveTo(v.x(o.a[0]), v.y(o.a[1]));
    ctx.lineTo(v.x(o.b[0]), v.y(o.b[1]));
    ctx.stroke();
    ctx.fillStyle = colour;
    ctx.font = "bold 13px sans-serif";
    const length = o.length_m !== undefined ? o.length_m : Math.hypot(o.b[0] - o.a[0], o.b[1] - o.a[1]);
    ctx.fillText(`${o.kind} ${length.toFixed(2)} m`, v.x((o.a[0] + o.b[0]) / 2) + 6, v.y((o.a[1] + o.b[1]) / 2) - 6);
  }
  if (state.robot) {
    const { x, y, yaw } = state.robot, r = 9;
    ctx.fillStyle = "#ff8f00";
    ctx.strokeStyle = "#000";
    ctx.lineWidth = 1;
    ctx.beginPath();
    // A triangle pointing along yaw (canvas y grows downwards).
    for (const [a, d] of [[0, r * 1.6], [2.5, r], [-2.5, r]]) {
      ctx.lineTo(v.x(x) + d * Math.cos(yaw + a), v.y(y) - d * Math.sin(yaw + a));
    }
    ctx.closePath();
    ctx.fill();
    ctx.stroke();
  }
}

let drawPending = false;
function redraw() {
  if (drawPending) return;
  drawPending = true;
  requestAnimationFrame(() => { drawPending = false; draw(); });
}

function decodePng(base64) {
  return new Promise((resolve, reject) => {
    const image = new Image();
    image.onload = () => resolve(image);
    image.onerror = () => reject(new Error("undecodable PNG"));
    image.src = `data:image/png;base64,${base64}`;
  });
}

// A whole map replaces the image; map_tiles first moves the held image to the frame's extent
// (by the origins' difference, docs/api.md), then pastes the changed tiles.
async function composeMap(frame) {
  const held = state.map;
  if (frame.type === "map_tiles" && (!held || held.version !== frame.base_version)) {
    throw new Error(`tiles for v${frame.base_version}, holding ${held ? "v" + held.version : "none"}`);
  }
  const image = document.createElement("canvas");
  image.width = frame.width;
  image.height = frame.height;
  const g = image.getContext("2d");
  g.imageSmoothingEnabled = false;
  if (frame.type === "map") {
    g.drawImage(await decodePng(frame.png_base64), 0, 0);
  } else {
    g.fillStyle = "rgb(205,205,205)";
    g.fillRect(0, 0, image.width, image.height);
    const res = frame.resolution;
    const dx = Math.round((held.origin[0] - frame.origin[0]) / res);
    const dy = Math.round((frame.origin[1] + frame.height * res - (held.origin[1] + held.height * res)) / res);
    g.drawImage(held.image, dx, dy);
    const tiles = await Promise.all(frame.tiles.map((t) => decodePng(t.png_base64)));
    frame.tiles.forEach((t, i) => g.drawImage(tiles[i], t.x, t.y));
  }
  state.map = { image, width: frame.width, height: frame.height, resolution: frame.resolution,
                origin: frame.origin, version: frame.version };
  document.getElementById("s-map").textContent =
    `v${frame.version}, ${frame.width} x ${frame.height} cells of ${(frame.resolution * 100).toFixed(1)} cm`;
  redraw();
}

// Frames are composed in arrival order, each after the previous one's images decoded.
let mapChain = Promise.resolve();
function onMap(frame, ws) {
  mapChain = mapChain.then(() => composeMap(frame)).catch((e) => {
    console.warn(`map: ${e.message}; reconnecting for a whole map`);
    state.map = null;
    ws.close();
  });
}

function onPoses(poses) {
  for (const p of poses) state.path.push([p.x, p.y]);
  if (poses.length) state.robot = poses[poses.length - 1];
  redraw();
}

function onObjects(doc) {
  state.objects = doc.objects || [];
  const body = document.querySelector("#objects tbody");
  body.replaceChildren(...state.objects.map((o) => {
    const row = document.createElement("tr");
    const cells = [o.id, o.kind, o.length_m !== undefined ? `${o.length_m.toFixed(2)} m` : "-",
                   o.confidence !== undefined ? o.confidence.toFixed(2) : "-"];
    for (const [i, text] of cells.entries()) {
      const td = document.createElement("td");
      td.textContent = text;
      if (i === 1) td.className = o.kind;
      row.appendChild(td);
    }
    return row;
  }));
  redraw();
}

function connect() {
  const badge = document.getElementById("connection");
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const ws = new WebSocket(`${scheme}://${location.host}/api/v1/live?map=tiles&status=1`);
  ws.onopen = () => { badge.textContent = "live"; badge.className = "badge live"; };
  ws.onclose = () => {
    badge.textContent = "disconnected";
    badge.className = "badge down";
    setTimeout(connect, 2000);
  };
  ws.onmessage = (event) => {
    const frame = JSON.parse(event.data);
    if (frame.type === "map" || frame.type === "map_tiles") onMap(frame, ws);
    else if (frame.type === "poses") onPoses(frame.poses);
    else if (frame.type === "scan") { state.scan = frame; state.robot = frame.pose; redraw(); }
    else if (frame.type === "objects") onObjects(frame);
    else if (frame.type === "status") { lastStatusFrame = Date.now(); onStatus(frame); }
  };
}

function latencyText(l) {
  return l && l.count ? `${(l.median_us / 1000).toFixed(2)} / ${(l.p99_us / 1000).toFixed(2)} ms` : "-";
}

// The WebSocket's status frames, and GET status while they do not come (not yet connected, or
// the connection dropped).
let lastStatusFrame = 0;
async function pollStatus() {
  if (Date.now() - lastStatusFrame > 2000) {
    try {
      onStatus(await (await fetch("/api/v1/status")).json());
    } catch (e) {
      document.getElementById("s-link").textContent = `no status (${e.message})`;
    }
  }
  setTimeout(pollStatus, 1000);
}

function onStatus(s) {
  const set = (id, text) => { document.getElementById(id).textContent = text; };
  set("s-link", `${s.source.link}${s.finished ? " (finished)" : ""}`);
  set("source", `${s.mode}: ${s.source.scene || s.source.input}`);
  set("s-rate", `${s.source.scan_rate_hz.toFixed(1)} scans/s`);
  set("s-processed", String(s.counters.scans_processed));
  set("s-dropped", `${s.counters.dropped} (live feed ${s.counters.live_feed_dropped})`);
  set("s-latency", `pre-filter ${latencyText(s.latency.prefilter)}, SLAM ${latencyText(s.latency.slam)}`);
  set("s-postfilter", s.postfilter ? `${s.postfilter.runs} (${s.postfilter.loop_closures} loop closures)` : "off");
  if (s.pose) set("s-pose", `x ${s.pose.x.toFixed(2)} m, y ${s.pose.y.toFixed(2)} m, yaw ${(s.pose.yaw * 180 / Math.PI).toFixed(1)} deg`);
}

async function start() {
  // The path so far (the WebSocket pushes only poses added after it connected), then live.
  try {
    const t = await (await fetch("/api/v1/trajectory")).json();
    onPoses(t.poses);
  } catch (e) { /* no trajectory yet */ }
  try { onObjects(await (await fetch("/api/v1/objects")).json()); } catch (e) { /* none yet */ }
  connect();
  pollStatus();
}

start();
