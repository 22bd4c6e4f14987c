// refmapd's live page (docs/page.md): the map, the robot and its path, the current scan, mirrors
// and glass, drawn on a canvas from the /api/v1/live WebSocket; the status from /api/v1/status
// once a second. Plain JavaScript, no library.
"use strict";

const KIND_COLOURS = { mirror: "#e61a1a", glass: "#00bfe6" };
const OTHER_COLOUR = "#999999";
const canvas = document.getElementById("map");
const ctx = canvas.getContext("2d");

const state = {
  map: null,       // {image, width, height, resolution, origin: [x, y], version}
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

function onMap(frame) {
  const image = new Image();
  image.onload = () => {
    state.map = { image, width: frame.width, height: frame.height, resolution: frame.resolution,
                  origin: frame.origin, version: frame.version };
    document.getElementById("s-map").textContent =
      `v${frame.version}, ${frame.width} x ${frame.height} cells of ${(frame.resolution * 100).toFixed(1)} cm`;
    redraw();
  };
  image.src = `data:image/png;base64,${frame.png_base64}`;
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
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/api/v1/live`);
  ws.onopen = () => { badge.textContent = "live"; badge.className = "badge live"; };
  ws.onclose = () => {
    badge.textContent = "disconnected";
    badge.className = "badge down";
    setTimeout(connect, 2000);
  };
  ws.onmessage = (event) => {
    const frame = JSON.parse(event.data);
    if (frame.type === "map") onMap(frame);
    else if (frame.type === "poses") onPoses(frame.poses);
    else if (frame.type === "scan") { state.scan = frame; state.robot = frame.pose; redraw(); }
    else if (frame.type === "objects") onObjects(frame);
  };
}

function latencyText(l) {
  return l && l.count ? `${(l.median_us / 1000).toFixed(2)} / ${(l.p99_us / 1000).toFixed(2)} ms` : "-";
}

async function pollStatus() {
  try {
    const s = await (await fetch("/api/v1/status")).json();
    const set = (id, text) => { document.getElementById(id).textContent = text; };
    set("s-link", `${s.source.link}${s.finished ? " (finished)" : ""}`);
    set("source", `${s.mode}: ${s.source.scene || s.source.input}`);
    set("s-rate", `${s.source.scan_rate_hz.toFixed(1)} scans/s`);
    set("s-processed", String(s.counters.scans_processed));
    set("s-dropped", `${s.counters.dropped} (live feed ${s.counters.live_feed_dropped})`);
    set("s-latency", `pre-filter ${latencyText(s.latency.prefilter)}, SLAM ${latencyText(s.latency.slam)}`);
    set("s-postfilter", s.postfilter ? `${s.postfilter.runs} (${s.postfilter.loop_closures} loop closures)` : "off");
    if (s.pose) set("s-pose", `x ${s.pose.x.toFixed(2)} m, y ${s.pose.y.toFixed(2)} m, yaw ${(s.pose.yaw * 180 / Math.PI).toFixed(1)} deg`);
  } catch (e) {
    document.getElementById("s-link").textContent = `no status (${e.message})`;
  }
  setTimeout(pollStatus, 1000);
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
