// Issue 17: the live page of GET / in a real browser. A real refmapd maps office-mirror from
// refmap-sim and then serves its final map (--keep-serving); Debian's headless Chromium loads
// http://127.0.0.1:PORT/, and the test checks the rendered page: the DOM (status text, the
// objects table against GET /api/v1/objects) and a screenshot (map cells where the page says it
// drew them: occupied cells dark, free cells light, mirrors red, glass cyan, path blue).
//
//   node page_test.js BIN_DIR WORK_DIR [SCREENSHOT_COPY]
"use strict";
const assert = require("assert/strict");
const fs = require("fs");
const path = require("path");
const { capturePage } = require("./headless_browser");
const { decodePng } = require("./png_decode");
const { get, getJson, parsePgm, startRun, timeoutScale, waitFor } = require("./refmapd_run");

const [binDir, workDir, screenshotArg] = process.argv.slice(2);
const screenshotCopy = screenshotArg || process.env.REFMAP_PAGE_SCREENSHOT;
if (!binDir || !workDir) {
  console.error("usage: node page_test.js BIN_DIR WORK_DIR [SCREENSHOT_COPY]");
  process.exit(2);
}

function near(rgb, target, tolerance) {
  return rgb.every((c, i) => Math.abs(c - target[i]) <= tolerance);
}

async function main() {
  const run = await startRun({ binDir, workDir, scene: "office-mirror", speed: 4 });
  const { port } = run;
  try {
    await waitFor("the run to finish", 240, async () => (await getJson(port, "/api/v1/status")).finished === true);
    const url = `http://127.0.0.1:${port}/`;
    const page = await get(port, "/");
    assert.equal(page.status, 200);
    assert.match(page.headers["content-type"], /^text\/html/);

    // Ready: the WebSocket is open, its first map is drawn and a status frame was shown.
    const { dom, png: shotBytes } = await capturePage({
      url, profileDir: path.join(workDir, "chromium-profile"), timeoutS: 60 * timeoutScale,
      readyExpression: "document.getElementById('connection').textContent === 'live' && " +
                       "!!document.getElementById('map').dataset.view && " +
                       "/finished/.test(document.getElementById('s-link').textContent)" });
    const shot = path.join(workDir, "page.png");
    fs.writeFileSync(shot, shotBytes);
    if (screenshotCopy) fs.copyFileSync(shot, screenshotCopy);

    // The DOM: status filled in from the WebSocket's status frames, one table row per object.
    const text = (id) => {
      const m = new RegExp(`id="${id}"[^>]*>([^<]*)<`).exec(dom);
      return m ? m[1] : null;
    };
    assert.match(text("connection"), /^live$/, "the WebSocket connected");
    assert.match(text("s-rate"), /scans\/s$/);
    assert.match(text("s-link"), /finished/);
    const status = await getJson(port, "/api/v1/status");
    assert.equal(text("s-processed"), String(status.counters.scans_processed));
    assert.match(text("s-postfilter"), new RegExp(`^${status.postfilter.runs} `));
    assert.match(text("s-latency"), /pre-filter [0-9.]+ \/ [0-9.]+ ms/);
    const objects = (await getJson(port, "/api/v1/objects")).objects;
    const rows = (dom.match(/<tr><td>/g) || []).length;
    assert.equal(rows, objects.length, "one table row per object");
    for (const o of objects) assert.ok(dom.includes(`${o.length_m.toFixed(2)} m`), `object ${o.id}'s length listed`);

    // The screenshot, where the page says it drew the map.
    const viewMatch = /data-view="([^"]*)"/.exec(dom);
    assert.ok(viewMatch, "the canvas was drawn");
    const view = JSON.parse(viewMatch[1].replace(/&quot;/g, '"'));
    const pgm = parsePgm((await get(port, "/api/v1/map.pgm")).body);
    assert.equal(view.map_width, pgm.width);
    const png = decodePng(fs.readFileSync(shot));
    const scale = view.px_per_cell * view.css_per_px;  // screen pixels per cell
    const screen = (col, rowFromTop) => [
      Math.floor(view.left + (view.ox + (col + 0.5) * view.px_per_cell) * view.css_per_px),
      Math.floor(view.top + (view.oy + (rowFromTop + 0.5) * view.px_per_cell) * view.css_per_px)];
    let occupied = 0, occupiedDark = 0, occupiedDrawn = 0, free = 0, freeLight = 0;
    for (let row = 0; row < pgm.height; ++row) {
      for (let col = 0; col < pgm.width; ++col) {
        const value = pgm.pixels[row * pgm.width + col];
        const [x, y] = screen(col, row);
        if (x < 0 || y < 0 || x >= png.width || y >= png.height) continue;
        const rgb = png.pixel(x, y);
        if (value === 0) {
          occupied++;
          // Dark: well below unknown (205) and free (254); the canvas is scaled by CSS, so a wall one
          // cell thick blends with its neighbours.
          const dark = Math.max(...rgb) < 130;
          if (dark) occupiedDark++;
          // Scan points (green) and objects lie on the walls and may cover them.
          if (dark || near(rgb, [0x43, 0xa0, 0x47], 50) || near(rgb, [0xe6, 0x1a, 0x1a], 50) ||
              near(rgb, [0x00, 0xbf, 0xe6], 50)) occupiedDrawn++;
          else if (process.env.REFMAP_PAGE_DEBUG) console.log("miss", col, row, rgb.join(","));
        } else if (value === 254) {
          free++;
          if (near(rgb, [254, 254, 254], 20)) freeLight++;
        }
      }
    }
    assert.ok(occupied > 100, `the map's occupied cells are on the screen (${occupied})`);
    // Objects, path and robot are drawn over some of them.
    assert.ok(occupiedDrawn / occupied > 0.9, `occupied cells drawn dark or under scan / objects: ${occupiedDrawn} / ${occupied}`);
    assert.ok(occupiedDark / occupied > 0.6, `occupied cells drawn dark: ${occupiedDark} / ${occupied}`);
    assert.ok(freeLight / free > 0.8, `free cells drawn light: ${freeLight} / ${free}`);

    let red = 0, cyan = 0, blue = 0;
    for (let y = 0; y < png.height; ++y) {
      for (let x = 0; x < png.width; ++x) {
        const rgb = png.pixel(x, y);
        if (near(rgb, [0xe6, 0x1a, 0x1a], 30)) red++;
        if (near(rgb, [0x00, 0xbf, 0xe6], 30)) cyan++;
        if (near(rgb, [0x15, 0x65, 0xc0], 30)) blue++;
      }
    }
    const mirrors = objects.filter((o) => o.kind === "mirror"), panes = objects.filter((o) => o.kind === "glass");
    assert.ok(mirrors.length > 0, "office-mirror's mirror was found");
    // A mirror's line is 5 canvas pixels wide and as long as the mirror (the legend's swatch is
    // about 100 pixels of each colour: more than that is the drawing).
    assert.ok(red > 150, `mirrors drawn red (${red} pixels)`);
    if (panes.length) assert.ok(cyan > 150, `glass drawn cyan (${cyan} pixels)`);
    assert.ok(blue > 150, `path drawn blue (${blue} pixels)`);
    console.log(`page_test: ok: ${occupiedDark}/${occupied} occupied cells dark (${occupiedDrawn} with scan and objects), ${freeLight}/${free} free light, ` +
                `${red} red, ${cyan} cyan, ${blue} path pixels, ${rows} objects listed, scale ${scale.toFixed(2)} px/cell`);
  } finally {
    const exit = await run.stop();
    if (exit.code !== 0) console.error(`refmapd exit ${JSON.stringify(exit)}`);
  }
}

main().catch((e) => {
  console.error(`page_test: FAILED: ${e.stack || e}`);
  process.exit(1);
});
