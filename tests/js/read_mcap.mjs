// Reads an MCAP file with Foxglove's own TypeScript readers (@mcap/core, @mcap/support's
// decompressors, @foxglove/rosmsg + rosmsg2-serialization for ros2msg/cdr, JSON.parse for json)
// and prints what Foxglove would see: the header, every channel with its schema, and every
// message decoded, as one JSON document on stdout. Exits 1 with the reason on stderr when a
// record or a message does not decode.
//
//   node read_mcap.mjs FILE [--max-per-topic N] [--topics T1,T2,...]
// (--topics: decode only these topics' messages; every channel is still described)
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { open, readFile } from "node:fs/promises";

const args = process.argv.slice(2);
const file = args[0];
const maxIndex = args.indexOf("--max-per-topic");
const maxPerTopic = maxIndex >= 0 ? Number(args[maxIndex + 1]) : Infinity;
const streamed = args.includes("--stream");
const topicsIndex = args.indexOf("--topics");
const onlyTopics = topicsIndex >= 0 ? new Set(args[topicsIndex + 1].split(",")) : undefined;

function plain(value) {
  if (typeof value === "bigint") return Number(value);
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (Array.isArray(value)) return value.map(plain);
  if (value && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

const decompressHandlers = await loadDecompressHandlers();
const decoders = new Map();
const textDecoder = new TextDecoder();

function decoderFor(schema, channel) {
  const key = channel.id;
  if (!decoders.has(key)) {
    let decode;
    if (channel.messageEncoding === "cdr" && schema.encoding === "ros2msg") {
      const reader = new MessageReader(parse(textDecoder.decode(schema.data), { ros2: true }));
      decode = (data) => reader.readMessage(data);
    } else if (channel.messageEncoding === "json") {
      decode = (data) => JSON.parse(textDecoder.decode(data));
    } else {
      decode = () => {
        throw new Error(`no decoder for ${channel.messageEncoding}/${schema?.encoding}`);
      };
    }
    decoders.set(key, decode);
  }
  return decoders.get(key);
}

const out = { header: null, channels: {}, messages: {}, counts: {}, attachments: [], metadata: {} };

function describeChannel(channel, schema) {
  if (channel.topic in out.channels) return; // the summary section repeats the channels
  out.channels[channel.topic] = {
    id: channel.id,
    messageEncoding: channel.messageEncoding,
    schemaName: schema?.name ?? null,
    schemaEncoding: schema?.encoding ?? null,
    schema: schema ? textDecoder.decode(schema.data) : null,
    metadata: Object.fromEntries(channel.metadata),
  };
  out.counts[channel.topic] = 0;
  out.messages[channel.topic] = [];
}

function take(channel, schema, message) {
  const topic = channel.topic;
  if (onlyTopics && !onlyTopics.has(topic)) return;
  const decoded = decoderFor(schema, channel)(message.data);
  out.counts[topic] += 1;
  if (out.messages[topic].length < maxPerTopic) {
    out.messages[topic].push({
      logTime: Number(message.logTime),
      logTimeNs: String(message.logTime),  // exact: ns since 1970 exceed a double's precision
      publishTime: Number(message.publishTime),
      sequence: message.sequence,
      data: plain(decoded),
    });
  }
}

try {
  if (streamed) {
    const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
    reader.append(new Uint8Array(await readFile(file)));
    const schemas = new Map();
    const channels = new Map();
    for (let record; (record = reader.nextRecord()); ) {
      if (record.type === "Header") out.header = { profile: record.profile, library: record.library };
      else if (record.type === "Schema") schemas.set(record.id, record);
      else if (record.type === "Channel") {
        channels.set(record.id, record);
        describeChannel(record, schemas.get(record.schemaId));
      } else if (record.type === "Message") {
        const channel = channels.get(record.channelId);
        take(channel, schemas.get(channel.schemaId), record);
      } else if (record.type === "Attachment") {
        out.attachments.push({ name: record.name, mediaType: record.mediaType, size: record.data.length });
      } else if (record.type === "Metadata") {
        out.metadata[record.name] = Object.fromEntries(record.metadata);
      }
    }
    if (!reader.done()) throw new Error("the file ends inside a record");
  } else {
    const handle = await open(file, "r");
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(handle),
      decompressHandlers,
    });
    out.header = { profile: reader.header.profile, library: reader.header.library };
    for (const channel of reader.channelsById.values()) {
      describeChannel(channel, reader.schemasById.get(channel.schemaId));
    }
    const wanted = onlyTopics ? { topics: [...onlyTopics] } : {};
    for await (const message of reader.readMessages(wanted)) {
      const channel = reader.channelsById.get(message.channelId);
      take(channel, reader.schemasById.get(channel.schemaId), message);
    }
    for await (const attachment of reader.readAttachments?.() ?? []) {
      out.attachments.push({ name: attachment.name, mediaType: attachment.mediaType, size: attachment.data.length });
    }
    for await (const metadata of reader.readMetadata?.() ?? []) {
      out.metadata[metadata.name] = Object.fromEntries(metadata.metadata);
    }
    await handle.close();
  }
} catch (error) {
  process.stderr.write(`read_mcap: ${file}: ${error?.stack ?? error}\n`);
  process.exit(1);
}
process.stdout.write(JSON.stringify(out));
