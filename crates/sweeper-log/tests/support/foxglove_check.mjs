// Reads an MCAP file the way Foxglove does, with Foxglove's own libraries:
// @mcap/core's indexed reader (summary, chunk index, message index), then
// each channel's ros2msg schema parsed by @foxglove/rosmsg and every message
// decoded by @foxglove/rosmsg2-serialization's CDR reader.
//
//   npm install @mcap/core@2.2.2 @foxglove/rosmsg@5.0.5 @foxglove/rosmsg2-serialization@3.1.0
//   node foxglove_check.mjs FILE.mcap
//
// Prints one line per topic (messages, schema) and exits non-zero on the
// first message that does not decode. A manual check (not run by CI).
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const path = process.argv[2];
const fh = await open(path, "r");
const size = BigInt((await fh.stat()).size);
const readable = {
  size: async () => size,
  read: async (offset, length) => {
    const buf = new Uint8Array(Number(length));
    await fh.read(buf, 0, Number(length), Number(offset));
    return buf;
  },
};
const reader = await McapIndexedReader.Initialize({ readable });
const readers = new Map();
for (const [id, ch] of reader.channelsById) {
  const schema = reader.schemasById.get(ch.schemaId);
  if (ch.messageEncoding !== "cdr" || schema?.encoding !== "ros2msg") {
    throw new Error(`${ch.topic}: encoding ${ch.messageEncoding}/${schema?.encoding}`);
  }
  const defs = parse(new TextDecoder().decode(schema.data), { ros2: true });
  readers.set(id, { topic: ch.topic, type: schema.name, reader: new MessageReader(defs), n: 0, last: -1n });
}
let total = 0;
for await (const m of reader.readMessages()) {
  const r = readers.get(m.channelId);
  const msg = r.reader.readMessage(m.data);
  if (msg === undefined || msg === null) throw new Error(`${r.topic}: message ${r.n} did not decode`);
  if (m.logTime < r.last) throw new Error(`${r.topic}: time goes back at ${r.n}`);
  r.last = m.logTime;
  r.n += 1;
  total += 1;
}
const stats = reader.statistics;
if (stats && Number(stats.messageCount) !== total) {
  throw new Error(`statistics say ${stats.messageCount} messages, read ${total}`);
}
for (const r of readers.values()) console.log(`${r.topic} ${r.n} ${r.type}`);
console.log(`ok: ${total} messages decoded by @mcap/core + @foxglove/rosmsg2-serialization`);
await fh.close();
