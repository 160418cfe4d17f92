#!/bin/sh
# Interoperability of a real vtb recording: `vtb run --record` with the given chunk compression,
# then the official MCAP readers (McapIndexedReader and McapStreamReader with CRC validation,
# tests/interop/read_mcap.mjs) must report the same channels, schema names and message counts as
# `vtb log info --json`.
#   vtb_recording_check.sh VTB COMPRESSION SOURCE_DIR WORK_DIR
# Exit status 77 (CTest: skipped) when node or the npm packages are missing.
set -eu
vtb=$1 compression=$2 source_dir=$3 work_dir=$4

command -v node >/dev/null 2>&1 || { echo "SKIPPED: node is not installed"; exit 77; }
for package in @mcap/core @mcap/nodejs @mcap/support; do
  [ -d "$source_dir/node_modules/$package" ] || { echo "SKIPPED: $package missing (run 'npm ci')"; exit 77; }
done

mkdir -p "$work_dir"
scenario="$work_dir/record_$compression.yaml"
sed "s/@COMPRESSION@/$compression/" "$source_dir/tests/fixtures/record-demo.yaml" >"$scenario"
timeout 120 "$vtb" run "$scenario" --quiet --out "$work_dir/run_$compression" >/dev/null
file="$work_dir/run_$compression/recording.mcap"
timeout 60 "$vtb" log info "$file" --json >"$work_dir/vtb_info_$compression.json"
timeout 60 node "$source_dir/tests/interop/read_mcap.mjs" "$file" >"$work_dir/node_$compression.json"

node - "$work_dir/vtb_info_$compression.json" "$work_dir/node_$compression.json" "$compression" <<'JS'
const fs = require("fs");
const vtb = JSON.parse(fs.readFileSync(process.argv[2], "utf8"));
const node = JSON.parse(fs.readFileSync(process.argv[3], "utf8"));
const compression = process.argv[4];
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
if (vtb.message_count < 100) { console.error(`too few messages: ${vtb.message_count}`); ok = false; }
if (!ok) process.exit(1);
console.log(`ok: ${vtb.message_count} messages on ${vtb.channels.length} channels (${compression}), both official readers agree with vtb log info`);
JS
