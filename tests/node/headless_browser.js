// Debian's headless Chromium driven over the DevTools protocol (the `ws` package): load a page,
// wait in real time until the page says it is ready, then read its DOM and take a screenshot.
// (--dump-dom and --screenshot run on virtual time, which can end before a WebSocket and the
// images it brings have arrived.)
"use strict";
const { spawn } = require("child_process");
const fs = require("fs");
const http = require("http");
const path = require("path");
const WebSocket = require("ws");

function getText(url) {
  return new Promise((resolve, reject) => {
    http.get(url, (res) => {
      let body = "";
      res.on("data", (c) => (body += c));
      res.on("end", () => resolve(body));
    }).on("error", reject);
  });
}

// Resolves with { dom, png } (png: a Buffer) once `readyExpression` evaluates truthy in the page,
// or rejects after `timeoutS`.
async function capturePage({ url, profileDir, readyExpression, timeoutS = 60, width = 1280, height = 860 }) {
  const binary = ["/usr/bin/chromium", "/usr/bin/chromium-browser"].find((b) => fs.existsSync(b));
  if (!binary) throw new Error("Debian's chromium is not installed (scripts/install-deps.sh)");
  const browser = spawn(binary, ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                                 "--force-device-scale-factor=1", `--window-size=${width},${height}`,
                                 `--user-data-dir=${path.resolve(profileDir)}`, "--remote-debugging-port=0",
                                 "about:blank"], { stdio: ["ignore", "ignore", "pipe"] });
  try {
    const devtools = await new Promise((resolve, reject) => {
      let err = "";
      const timer = setTimeout(() => reject(new Error(`chromium printed no DevTools address:\n${err}`)), 30000);
      browser.stderr.on("data", (chunk) => {
        err += chunk;
        const m = /DevTools listening on ws:\/\/([^/]+)\//.exec(err);
        if (m) { clearTimeout(timer); resolve(m[1]); }
      });
      browser.on("exit", (code) => reject(new Error(`chromium exited ${code}:\n${err}`)));
    });
    const targets = JSON.parse(await getText(`http://${devtools}/json/list`));
    const target = targets.find((t) => t.type === "page");
    const ws = new WebSocket(target.webSocketDebuggerUrl);
    await new Promise((resolve, reject) => { ws.once("open", resolve); ws.once("error", reject); });
    let nextId = 1;
    const pending = new Map();
    ws.on("message", (data) => {
      const msg = JSON.parse(data);
      if (msg.id && pending.has(msg.id)) {
        const { resolve, reject } = pending.get(msg.id);
        pending.delete(msg.id);
        msg.error ? reject(new Error(`${msg.error.message}`)) : resolve(msg.result);
      }
    });
    const send = (method, params = {}) => new Promise((resolve, reject) => {
      const id = nextId++;
      pending.set(id, { resolve, reject });
      ws.send(JSON.stringify({ id, method, params }));
    });
    const evaluate = async (expression) =>
      (await send("Runtime.evaluate", { expression, returnByValue: true })).result.value;

    await send("Page.enable");
    await send("Page.navigate", { url });
    const deadline = Date.now() + timeoutS * 1000;
    while (!(await evaluate(readyExpression).catch(() => false))) {
      if (Date.now() > deadline) throw new Error(`the page was not ready within ${timeoutS} s (${readyExpression})`);
      await new Promise((r) => setTimeout(r, 200));
    }
    // One more frame, so that what the page drew last is on the screen.
    await evaluate("new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => r(true))))");
    const dom = await evaluate("document.documentElement.outerHTML");
    const png = Buffer.from((await send("Page.captureScreenshot", { format: "png" })).data, "base64");
    ws.close();
    return { dom, png };
  } finally {
    browser.kill("SIGKILL");
  }
}

module.exports = { capturePage };
