#!/bin/sh
# Interoperability of a real vtb recording: `vtb run --record` with the given chunk compression,
# then the official MCAP readers (McapIndexedReader and McapStreamReader with CRC validation,
# tests/interop/read_mcap.mjs) must report the same channels, schema names and message counts as
# `vtb log info --json`.
#   vtb_recording_check.sh VTB COMPRESSION SOURCE_DIR WORK_DIR [FIXTURE IMAGES]
# FIXTURE (default record-demo) names tests/fixtures/FIXTURE.yaml; IMAGES (raw | png | jpeg)
# replaces its @IMAGES@ and then the Foxglove image views must be there: foxglove.RawImage (the
# depth image, and the camera image with raw) and, with png / jpeg, foxglove.CompressedImage.
# Exit status 77 (CTest: skipped) when node or the npm packages are missing.
set -eu
vtb=$1 compression=$2 source_dir=$3 work_dir=$4 fixture=${5:-record-demo} images=${6:-}

command -v node >/dev/null 2>&1 || { echo "SKIPPED: node is not installed"; exit 77; }
for package in @mcap/core @mcap/nodejs @mcap/support; do
  [ -d "$source_dir/node_modules/$package" ] || { echo "SKIPPED: $package missing (run 'npm ci')"; exit 77; }
done

mkdir -p "$work_dir"
name="${fixture}_$compression${images:+_$images}"
scenario="$work_dir/$name.yaml"
sed "s/@COMPRESSION@/$compression/; s/@IMAGES@/$images/" "$source_dir/tests/fixtures/$fixture.yaml" >"$scenario"
timeout 120 "$vtb" run "$scenario" --quiet --out "$work_dir/run_$name" >/dev/null
file="$work_dir/run_$name/recording.mcap"
timeout 60 "$vtb" log info "$file" --json >"$work_dir/vtb_info_$name.json"
# --single-threaded: see src/mcap/test/interop_check.sh (a rare deadlock of Node at exit).
timeout 60 node --single-threaded "$source_dir/tests/interop/read_mcap.mjs" "$file" >"$work_dir/node_$name.json"

node - "$work_dir/vtb_info_$name.json" "$work_dir/node_$name.json" "$compression" "$images" <<'JS'
const fs = require("fs");
const vtb = JSON.parse(fs.readFileSync(process.argv[2], "utf8"));
const node = JSON.parse(fs.readFileSync(process.argv[3], "utf8"));
const compression = process.argv[4];
const images = process.argv[5] || "";
const key = (channels) =>
  JSON.stringify(channels.map((c) => [c.topic, c.schema, c.message_count]).sort());
let ok = true;
if (JSON.stringify(vtb.compressions) !== JSON.stringify([compression])) {
  console.error(`vtb log info says compressions ${JSON.stringify(vtb.compressions)}, expected ["${compression}"]`);
  ok = false;
}
for (const reader of ["indexed", "stream"]) {
  const got = node[reader];
  if (got.message_count !== vtb.message_count || key(got.channels) !== key(vtb.channels)) {
    console.error(`${reader}: official reader ${key(got.channels)} (${got.message_count}) != vtb ${key(vtb.channels)} (${vtb.message_count})`);
    ok = false;
  }
}
if (images) {
  // Image views as the official reader sees them: schema name and messages on the camera's views.
  const views = (schema) => node.indexed.channels.filter((c) => c.schema === schema && c.message_count > 0);
  const want = images === "raw" ? { "foxglove.RawImage": 2 } : { "foxglove.RawImage": 1, "foxglove.CompressedImage": 1 };
  for (const [schema, n] of Object.entries(want)) {
    if (views(schema).length !== n) {
      console.error(`images: ${images}: expected ${n} channel(s) of ${schema}, got ${JSON.stringify(views(schema))}`);
      ok = false;
    }
  }
  const image = node.indexed.channels.find((c) => c.topic === "camera.image");
  const view = node.indexed.channels.find((c) => c.topic === "camera.image/foxglove");
  if (!image || !view || image.schema !== "vtb.Image" || view.message_count !== image.message_count || image.message_count < 10) {
    console.error(`camera.image ${JSON.stringify(image)} and its view ${JSON.stringify(view)} must have the same count (>= 10)`);
    ok = false;
  }
}
if (vtb.message_count < 100) { console.error(`too few messages: ${vtb.message_count}`); ok = false; }
if (!ok) process.exit(1);
console.log(`ok: ${vtb.message_count} messages on ${vtb.channels.length} channels (${compression}${images ? ", images " + images : ""}), both official readers agree with vtb log info`);
JS
