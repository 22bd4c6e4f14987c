#!/usr/bin/env bash
# Regenerates daemon/http/foxglove_schemas/*.json, the JSON Schemas of the Foxglove message types
# refmapd publishes (docs/foxglove.md), from the npm package @foxglove/schemas that
# scripts/install-node-deps.sh installs into tests/node/ (its version is pinned by
# tests/node/package-lock.json). The files are committed; the build embeds them into refmapd,
# so nothing is fetched at run time. Run this after updating @foxglove/schemas.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-node-deps.sh
out=daemon/http/foxglove_schemas
mkdir -p "$out"
cd tests/node
node - "../../$out" <<'JS'
const fs = require("fs");
const path = require("path");
const schemas = require("@foxglove/schemas/jsonschema");
const version = require("@foxglove/schemas/package.json").version;
const wanted = ["Grid", "LaserScan", "FrameTransform", "PosesInFrame", "SceneUpdate", "PointCloud"];
const out = process.argv[2];
for (const name of wanted) {
  if (!schemas[name]) throw new Error(`@foxglove/schemas ${version} has no ${name}`);
  fs.writeFileSync(path.join(out, `${name}.json`), JSON.stringify(schemas[name]) + "\n");
}
fs.writeFileSync(path.join(out, "VERSION"), `@foxglove/schemas ${version}\n`);
console.log(`generate-foxglove-schemas: ${wanted.length} schemas of @foxglove/schemas ${version} in ${out}`);
JS
