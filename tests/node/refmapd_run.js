// A real refmapd mapping a bundled scene from a real refmap-sim on loopback, for the node tests:
// refmap-sim --once serves the scene, refmapd --stop-on-disconnect --keep-serving maps it and
// then serves the final map. Helpers to read its HTTP API.
"use strict";
const { spawn } = require("child_process");
const fs = require("fs");
const http = require("http");
const path = require("path");

// REFMAP_TEST_TIMEOUT_SCALE (ctest passes the CMake option of that name; 5 in the sanitizer trees
// of scripts/sanitize.sh): every wait is that many times longer, and the simulated scanner that
// many times slower, so that a slow build keeps up with the scans as a normal one does. What the
// tests assert does not change.
const timeoutScale = Number(process.env.REFMAP_TEST_TIMEOUT_SCALE) > 0 ? Number(process.env.REFMAP_TEST_TIMEOUT_SCALE) : 1;

function sleep(ms) {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

async function waitFor(what, unscaledSeconds, check) {
  const seconds = unscaledSeconds * timeoutScale;
  const end = Date.now() + seconds * 1000;
  for (;;) {
    const value = await check();
    if (value) return value;
    if (Date.now() > end) throw new Error(`timed out after ${seconds} s waiting for ${what}`);
    await sleep(50);
  }
}

function get(port, target) {
  return new Promise((resolve, reject) => {
    const req = http.get({ host: "127.0.0.1", port, path: target }, (res) => {
      const chunks = [];
      res.on("data", (c) => chunks.push(c));
      res.on("end", () => resolve({ status: res.statusCode, headers: res.headers, body: Buffer.concat(chunks) }));
    });
    req.on("error", reject);
  });
}

async function getJson(port, target) {
  const res = await get(port, target);
  if (res.status !== 200) throw new Error(`GET ${target}: ${res.status} ${res.body}`);
  return JSON.parse(res.body.toString());
}

// PGM P5 (8 bit) -> {width, height, pixels}: the header is "P5\n<w> <h>\n255\n" (comments allowed).
function parsePgm(buffer) {
  let pos = 0;
  const tokens = [];
  while (tokens.length < 4) {
    while (/\s/.test(String.fromCharCode(buffer[pos]))) pos++;
    if (buffer[pos] === 0x23) {
      while (buffer[pos] !== 0x0a) pos++;
      continue;
    }
    let start = pos;
    while (!/\s/.test(String.fromCharCode(buffer[pos]))) pos++;
    tokens.push(buffer.subarray(start, pos).toString());
  }
  pos++;  // the single whitespace after maxval
  if (tokens[0] !== "P5") throw new Error(`not a PGM P5: ${tokens[0]}`);
  const width = Number(tokens[1]), height = Number(tokens[2]);
  return { width, height, pixels: buffer.subarray(pos, pos + width * height) };
}

// Starts refmap-sim and refmapd; resolves to {port, outDir, stop()} once refmapd serves.
async function startRun({ binDir, workDir, scene, speed, extraArgs = [] }) {
  fs.mkdirSync(workDir, { recursive: true });
  const portFile = path.join(workDir, "sim.port");
  fs.rmSync(portFile, { force: true });
  const sourceDir = path.resolve(__dirname, "..", "..");
  const children = [];
  const logOf = (name, child) => {
    const log = fs.createWriteStream(path.join(workDir, name));
    child.stdout.pipe(log);
    child.stderr.pipe(log);
    return log;
  };
  const sim = spawn(path.join(binDir, "refmap-sim"), [
    "--scene", path.join(sourceDir, "config", "scenes", `${scene}.yaml`), "--listen", "127.0.0.1:0",
    "--port-file", portFile, "--speed", String(speed / timeoutScale), "--once", "--quiet"]);
  children.push(sim);
  logOf("refmap-sim.log", sim);
  const simPort = await waitFor("refmap-sim's port file", 30, () =>
    fs.existsSync(portFile) ? fs.readFileSync(portFile, "utf8").trim() : null);

  const outDir = path.join(workDir, "out");
  const refmapd = spawn(path.join(binDir, "refmapd"), [
    "--scanner", `127.0.0.1:${simPort}`, "--stop-on-disconnect", "--keep-serving",
    "--http", "127.0.0.1:0", "--output-dir", outDir, ...extraArgs]);
  children.push(refmapd);
  let output = "";
  refmapd.stdout.on("data", (d) => { output += d; });
  refmapd.stderr.on("data", (d) => { output += d; });
  const exited = new Promise((resolve) => refmapd.on("exit", (code, signal) => resolve({ code, signal })));
  const port = await waitFor("refmapd's listening line", 30, () => {
    const m = /serving http:\/\/127\.0\.0\.1:(\d+)\//.exec(output);
    return m ? Number(m[1]) : null;
  });
  return {
    port,
    outDir,
    output: () => output,
    async stop() {
      refmapd.kill("SIGINT");
      const status = await exited;
      fs.writeFileSync(path.join(workDir, "refmapd.log"), output);
      for (const c of children) if (c.exitCode === null) c.kill("SIGTERM");
      return status;
    },
  };
}

module.exports = { timeoutScale, sleep, waitFor, get, getJson, parsePgm, startRun };
