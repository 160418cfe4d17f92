#!/bin/sh
# Regenerates the fuzz seed corpus with our own writer (small files; named *.bin because *.mcap is
# git-ignored).   src/mcap/fuzz/make_corpus.sh BUILD_DIR
set -eu
build=${1:?usage: make_corpus.sh BUILD_DIR}
writer="$build/src/mcap/mcap_sample_writer"
corpus="$(dirname "$0")/corpus"
mkdir -p "$corpus"
for compression in zstd lz4 none; do
  "$writer" "$corpus/seed_$compression.bin" --messages 12 --compression "$compression" --chunk-size 1024 >/dev/null
done
# A recording cut off in the middle (what a killed recorder leaves behind).
size=$(wc -c <"$corpus/seed_none.bin")
head -c $((size * 2 / 3)) "$corpus/seed_none.bin" >"$corpus/seed_truncated.bin"
ls -l "$corpus"
