#!/usr/bin/env node
// Reads an MCAP file with the official TypeScript readers (@mcap/core) — once through the index
// (McapIndexedReader) and once record by record (McapStreamReader, CRCs validated) — and prints
//   {"indexed": {channels:[{topic, schema, message_count}], message_count},
//    "stream":  {channels:[...], message_count}}
// Exits 1 if either reader throws or the two disagree; 2 on bad usage.
//
//   node tests/interop/read_mcap.mjs FILE.mcap

import { open, readFile } from "node:fs/promises";
import process from "node:process";

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";

function tally(channelsById, schemasById, countsByChannel) {
  const channels = [...channelsById.values()]
    .map((channel) => ({
      topic: channel.topic,
      schema: schemasById.get(channel.schemaId)?.name ?? "",
      message_count: countsByChannel.get(channel.id) ?? 0,
    }))
    .sort((a, b) => (a.topic < b.topic ? -1 : a.topic > b.topic ? 1 : 0));
  const message_count = [...countsByChannel.values()].reduce((sum, n) => sum + n, 0);
  return { channels, message_count };
}

async function readIndexed(path, decompressHandlers) {
  const handle = await open(path, "r");
  try {
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(handle),
      decompressHandlers,
    });
    const counts = new Map();
    let previousLogTime = -1n;
    for await (const message of reader.readMessages()) {
      if (message.logTime < previousLogTime) {
        throw new Error(`indexed reader: messages out of log-time order at ${message.logTime}`);
      }
      previousLogTime = message.logTime;
      counts.set(message.channelId, (counts.get(message.channelId) ?? 0) + 1);
    }
    return tally(reader.channelsById, reader.schemasById, counts);
  } finally {
    await handle.close();
  }
}

async function readStream(path, decompressHandlers) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(await readFile(path));
  const channels = new Map();
  const schemas = new Map();
  const counts = new Map();
  let sawFooter = false;
  for (let record; (record = reader.nextRecord()); ) {
    switch (record.type) {
      case "Schema":
        schemas.set(record.id, record);
        break;
      case "Channel":
        channels.set(record.id, record);
        break;
      case "Message":
        counts.set(record.channelId, (counts.get(record.channelId) ?? 0) + 1);
        break;
      case "Footer":
        sawFooter = true;
        break;
      default:
        break;
    }
  }
  if (!reader.done() || !sawFooter) {
    throw new Error("stream reader: the file ended before its footer and closing magic");
  }
  return tally(channels, schemas, counts);
}

async function main() {
  const path = process.argv[2];
  if (!path || process.argv.length !== 3) {
    console.error("usage: node tests/interop/read_mcap.mjs FILE.mcap");
    process.exit(2);
  }
  const decompressHandlers = await loadDecompressHandlers();
  let indexed;
  let stream;
  try {
    indexed = await readIndexed(path, decompressHandlers);
    stream = await readStream(path, decompressHandlers);
  } catch (error) {
    console.error(`read_mcap: ${path}: ${error instanceof Error ? error.message : String(error)}`);
    process.exit(1);
  }
  console.log(JSON.stringify({ indexed, stream }));
  if (JSON.stringify(indexed) !== JSON.stringify(stream)) {
    console.error("read_mcap: the indexed and the stream reader disagree");
    process.exit(1);
  }
}

await main();
// Exit explicitly: after @mcap/support has loaded its WebAssembly decompressors, Node can stay
// alive after the last task while V8 finishes compiling them in the background (nodejs/node#36616,
// the likely cause): on a loaded machine (CI, 2026-12-13) the reader printed its complete output
// and then did not exit within the test's 60 s.
// Output to files and pipes is synchronous on Linux, so nothing printed is lost.
// The explicit exit has a failure of its own: now and then (about once in 50 runs on a loaded
// machine, 2026-12-22) Node 20 deadlocks in it. The main thread joins V8's worker threads while a
// background TurboFan job waits for a garbage collection that only the exiting main thread could
// run (gdb: NodePlatform::Shutdown joining, CollectionBarrier::AwaitCollectionBackground waiting).
// The test drivers therefore run this script with --single-threaded (no V8 background threads):
// 0 hangs in 200 runs under the same load, against 3 in 152 without it.
process.exit(0);
