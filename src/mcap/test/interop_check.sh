#!/bin/sh
# CTest driver for the MCAP interoperability test: writes a sample file with our writer, reads it
# with the official TypeScript readers (tests/interop/read_mcap.mjs) and compares the counts.
#   interop_check.sh MCAP_SAMPLE_WRITER COMPRESSION SOURCE_DIR WORK_DIR
# Exit status 77 (reported by CTest as skipped) when node or node_modules is missing.
set -eu
writer=$1 compression=$2 source_dir=$3 work_dir=$4

if ! command -v node >/dev/null 2>&1; then
  echo "SKIPPED: node is not installed"
  exit 77
fi
for package in @mcap/core @mcap/nodejs @mcap/support; do
  if [ ! -d "$source_dir/node_modules/$package" ]; then
    echo "SKIPPED: $source_dir/node_modules/$package is missing (run 'npm ci' in $source_dir)"
    exit 77
  fi
done

# Each step gets its own time limit so that a hang names the step that hung.
step() {
  name=$1
  shift
  status=0
  timeout 60 "$@" || status=$?
  if [ "$status" -ne 0 ]; then
    echo "FAILED: $name (exit status $status; 124 means it timed out after 60 s)" >&2
    exit 1
  fi
}

mkdir -p "$work_dir"
file="$work_dir/sample_$compression.mcap"
step "mcap_sample_writer" sh -c '"$1" "$2" --messages 2999 --compression "$3" --chunk-size 8192 >"$4"' sh \
  "$writer" "$file" "$compression" "$work_dir/expected_$compression.json"
# --single-threaded: no V8 background threads. With them, Node 20 sometimes deadlocked in
# process.exit() (the main thread joining a background compile job that waited for a GC), about
# once in 50 runs on a loaded machine; read_mcap.mjs's comment has the details.
step "read_mcap.mjs" sh -c 'node --single-threaded "$1" "$2" >"$3"' sh \
  "$source_dir/tests/interop/read_mcap.mjs" "$file" "$work_dir/actual_$compression.json"

node - "$work_dir/expected_$compression.json" "$work_dir/actual_$compression.json" <<'JS'
const fs = require("fs");
const expected = JSON.parse(fs.readFileSync(process.argv[2], "utf8"));
const actual = JSON.parse(fs.readFileSync(process.argv[3], "utf8"));
const counts = (summary) =>
  JSON.stringify(Object.fromEntries(summary.channels.map((c) => [c.topic, c.message_count]).sort()));
let ok = true;
for (const reader of ["indexed", "stream"]) {
  const got = actual[reader];
  if (got.message_count !== expected.message_count || counts(got) !== counts(expected)) {
    console.error(`${reader} reader: expected ${counts(expected)} (${expected.message_count} messages), ` +
                  `got ${counts(got)} (${got.message_count} messages)`);
    ok = false;
  }
}
if (!ok) process.exit(1);
console.log(`ok: ${expected.message_count} messages on ${expected.channels.length} topics, ` +
            `${expected.chunk_count} chunks, read by McapIndexedReader and McapStreamReader`);
JS
