// Issue 17: "every document's commands still work as written". Every command line in README.md
// and docs/*.md (fenced blocks and inline code) that runs one of refmap's binaries or scripts is
// checked against the real thing: the binary or script exists, and every --flag the line uses is
// one the binary's --help (or the script's own text) names. A renamed or removed flag, or a
// script that went away, fails here with the document and line.
//
//   node doc_commands_test.js BIN_DIR WORK_DIR SOURCE_DIR
"use strict";
const assert = require("assert/strict");
const { execFileSync } = require("child_process");
const fs = require("fs");
const path = require("path");

const [binDir, , sourceDir] = process.argv.slice(2);
if (!binDir || !sourceDir) {
  console.error("usage: node doc_commands_test.js BIN_DIR WORK_DIR SOURCE_DIR");
  process.exit(2);
}

const BINARIES = ["refmapd", "refmap-sim", "refmap-eval", "refmap-capture", "refmap-pull", "refmap-scip-dump",
                  "refmap-checkpoint-torture"];

// The command lines of a Markdown text: each line of a fenced block, and each inline code span,
// whose first word (after `$ `, `sudo` and VAR=value settings) is a binary or a script of ours.
function commandLines(text) {
  const out = [];
  const consider = (line, lineNo) => {
    let words = line.trim().replace(/^\$\s+/, "").split(/\s+/);
    while (words.length && /^[A-Z_][A-Z0-9_]*=/.test(words[0])) words.shift();
    if (words[0] === "sudo") words.shift();
    if (!words.length) return;
    const first = words[0].replace(/^\/usr\/bin\//, "");
    if (BINARIES.includes(first) || /^(\.\/)?(scripts\/[\w.-]+\.sh|run\.sh|test\.sh)$/.test(first)) {
      out.push({ words: [first, ...words.slice(1)], line: lineNo, text: line.trim() });
    }
  };
  const lines = text.split("\n");
  let fenced = false;
  lines.forEach((line, i) => {
    if (/^\s*```/.test(line)) { fenced = !fenced; return; }
    if (fenced) { consider(line, i + 1); return; }
    for (const m of line.matchAll(/`([^`]+)`/g)) consider(m[1], i + 1);
  });
  return out;
}

const helpCache = new Map();
function helpOf(binary) {
  if (!helpCache.has(binary)) {
    let text;
    try {
      text = execFileSync(path.join(binDir, binary), ["--help"], { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] });
    } catch (e) {
      text = `${e.stdout || ""}${e.stderr || ""}`;  // some print their usage with a non-zero exit
    }
    helpCache.set(binary, text);
  }
  return helpCache.get(binary);
}

function flagsOf(words) {
  // --flag or --flag=value; "--" alone ends options; placeholders like --flag=N stay --flag.
  return words.filter((w) => /^--[a-z0-9][a-z0-9-]*/.test(w)).map((w) => /^--[a-z0-9][a-z0-9-]*/.exec(w)[0]);
}

function main() {
  const docs = ["README.md", ...fs.readdirSync(path.join(sourceDir, "docs")).filter((f) => f.endsWith(".md"))
    .map((f) => path.join("docs", f))];
  const problems = [];
  let checked = 0;
  for (const doc of docs) {
    for (const cmd of commandLines(fs.readFileSync(path.join(sourceDir, doc), "utf8"))) {
      const [first, ...rest] = cmd.words;
      const where = `${doc}:${cmd.line}: ${cmd.text}`;
      let known;
      if (BINARIES.includes(first)) {
        if (!fs.existsSync(path.join(binDir, first))) { problems.push(`${where}\n  ${first} is not built`); continue; }
        known = helpOf(first);
      } else {
        const script = path.join(sourceDir, first.replace(/^\.\//, ""));
        if (!fs.existsSync(script)) { problems.push(`${where}\n  ${first} does not exist`); continue; }
        try { fs.accessSync(script, fs.constants.X_OK); } catch { problems.push(`${where}\n  ${first} is not executable`); continue; }
        known = fs.readFileSync(script, "utf8");
        // run.sh and test.sh hand other flags to refmapd (their usage says so).
        if (/run\.sh$/.test(first)) known += helpOf("refmapd");
      }
      for (const flag of flagsOf(rest)) {
        if (!new RegExp(`${flag}(?![a-z0-9-])`).test(known)) problems.push(`${where}\n  ${flag}: not in ${first}'s options`);
      }
      ++checked;
    }
  }
  assert.ok(checked > 50, `the documents' command lines were found (${checked})`);
  if (problems.length) {
    console.error(`doc_commands_test: ${problems.length} problem(s):\n${problems.join("\n")}`);
    process.exit(1);
  }
  console.log(`doc_commands_test: ok: ${checked} command lines in ${docs.length} documents`);
}

main();
