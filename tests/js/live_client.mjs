// Talks to a live mcaframe server with Foxglove's own protocol client (@foxglove/ws-protocol's
// FoxgloveClient over `ws`), decoding every message with @foxglove/rosmsg2-serialization against
// the schema the server advertised, as the Foxglove app does. Runs the steps given as JSON and
// prints one JSON document: server info, channels, services, decoded messages (each tagged with
// the number of steps finished when it arrived; logTime in ns as a decimal string, beyond a
// double's precision), each step's result and every status message.
//
//   node live_client.mjs URL STEPS_JSON
//
// Steps: {"op": "subscribe", "topics": [...] | "all", "decode"?: false (only count them),
// "await"?: true (wait for topics advertised later)}, {"op": "wait", "topic": T, "count": N},
// {"op": "get", "names": [...]}, {"op": "set", "parameters": [{"name", "value"}]},
// {"op": "subscribe_parameters", "names": [...]}, {"op": "call", "service": S, "request": {}},
// {"op": "sleep", "ms": N}, {"op": "stall"} (stop reading, forever: a stuck client),
// {"op": "pause", "ms": N} (stop reading for N ms, then read on: a client that fell behind),
// {"op": "wait_count", "topic": T, "count": N} (messages received, decoded or not),
// {"op": "quiet", "ms": N} (until no message came for N ms), {"op": "wait", "topic": T,
// "count": N, "match": {...}} counts only messages whose data has these fields' values (a key
// "a.b" is field b of field a),
// {"op": "playback", "command": "play" | "pause", "speed": X, "seek": NS | null}. Exits 1 with the reason on stderr on a protocol error or timeout.
import wsProtocol from "@foxglove/ws-protocol";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

const [url, stepsText] = process.argv.slice(2);
const steps = JSON.parse(stepsText);
const MAX_PER_TOPIC = 5000;
const TIMEOUT_MS = Number(process.env.LIVE_CLIENT_TIMEOUT_MS ?? 20000);

const out = {
  serverInfo: null, channels: {}, services: {}, messages: {}, results: [], statuses: [],
  parameterUpdates: [], counts: {},
};
let lastMessageAt = Date.now();
const channelsById = new Map();
const readers = new Map();
const waiters = [];
let stepsDone = 0;
const textDecoder = new TextDecoder();

function plain(value) {
  if (typeof value === "bigint") return Number(value);
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (Array.isArray(value)) return value.map(plain);
  if (value && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

function fail(message) {
  process.stderr.write(`live_client: ${message}\n`);
  process.exit(1);
}

const timer = setTimeout(() => fail(`timed out after ${TIMEOUT_MS} ms at step ${stepsDone}`),
  TIMEOUT_MS);

function waitFor(predicate, what) {
  return new Promise((resolve) => {
    if (predicate()) return resolve();
    waiters.push({ predicate, resolve, what });
  });
}

function poke() {
  for (let i = waiters.length - 1; i >= 0; i--) {
    if (waiters[i].predicate()) {
      waiters[i].resolve();
      waiters.splice(i, 1);
    }
  }
}

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL, "foxglove.sdk.v1"]);
const client = new FoxgloveClient({ ws });
let pendingAnswer = null;

// Playback states (binary opcode 5, newer than this client) are read off the socket here; the
// client itself reports them as an unknown opcode, which is not an error of the server's.
out.playbackStates = [];
const PLAYBACK_STATUS = ["playing", "paused", "buffering", "ended"];
ws.on("message", (raw, isBinary) => {
  if (!isBinary) return;
  const data = raw instanceof ArrayBuffer ? new Uint8Array(raw)
    : new Uint8Array(raw.buffer, raw.byteOffset, raw.byteLength);
  if (data[0] !== 5) return;
  const view = new DataView(data.buffer, data.byteOffset, data.byteLength);
  const idLength = view.getUint32(15, true);
  out.playbackStates.push({
    status: PLAYBACK_STATUS[view.getUint8(1)], currentTime: Number(view.getBigUint64(2, true)),
    speed: view.getFloat32(10, true), didSeek: view.getUint8(14) !== 0,
    requestId: textDecoder.decode(data.subarray(19, 19 + idLength)), step: stepsDone,
  });
  poke();
});
client.on("error", (error) => {
  if (String(error?.message).includes("binary message: 5")) return;
  fail(`client error: ${error?.message ?? error}`);
});
client.on("serverInfo", (info) => { out.serverInfo = info; poke(); });
client.on("status", (status) => { out.statuses.push(status); poke(); });
client.on("advertise", (channels) => {
  for (const channel of channels) {
    channelsById.set(channel.id, channel);
    out.channels[channel.topic] = {
      id: channel.id, encoding: channel.encoding, schemaName: channel.schemaName,
      schemaEncoding: channel.schemaEncoding ?? null, schema: channel.schema,
    };
  }
  poke();
});
client.on("advertiseServices", (services) => {
  for (const service of services) out.services[service.name] = service;
  poke();
});
const countOnly = new Set();  // subscriptions made with "decode": false
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const channel = subscriptions.get(subscriptionId);
  if (countOnly.has(subscriptionId)) {
    out.counts[channel.topic] = (out.counts[channel.topic] ?? 0) + 1;
    lastMessageAt = Date.now();
    poke();
    return;
  }
  let decode = readers.get(channel.id);
  if (!decode) {
    if (channel.encoding === "cdr" && channel.schemaEncoding === "ros2msg") {
      const reader = new MessageReader(parse(channel.schema, { ros2: true }));
      decode = (bytes) => reader.readMessage(bytes);
    } else if (channel.encoding === "json") {
      decode = (bytes) => JSON.parse(textDecoder.decode(bytes));
    } else {
      fail(`no decoder for ${channel.topic}: ${channel.encoding}/${channel.schemaEncoding}`);
    }
    readers.set(channel.id, decode);
  }
  out.counts[channel.topic] = (out.counts[channel.topic] ?? 0) + 1;
  lastMessageAt = Date.now();
  const list = (out.messages[channel.topic] ??= []);
  const decoded = decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
  if (list.length < MAX_PER_TOPIC) {
    list.push({ logTime: String(timestamp), step: stepsDone, data: plain(decoded) });
  }
  poke();
});
client.on("parameterValues", ({ parameters, id }) => {
  if (pendingAnswer && id === pendingAnswer.id) {
    pendingAnswer.resolve(parameters);
  } else {
    out.parameterUpdates.push({ step: stepsDone, parameters });
  }
});
client.on("serviceCallResponse", (response) => {
  if (pendingAnswer && response.callId === pendingAnswer.id) {
    pendingAnswer.resolve({ ok: JSON.parse(textDecoder.decode(response.data)) });
  }
});
client.on("serviceCallFailure", (failure) => {
  if (pendingAnswer && failure.callId === pendingAnswer.id) {
    pendingAnswer.resolve({ error: failure.message });
  }
});

const subscriptions = new Map();
let callId = 1;

function answer(id) {
  return new Promise((resolve) => { pendingAnswer = { id, resolve }; });
}

async function run() {
  await waitFor(() => out.serverInfo !== null, "server info");
  await waitFor(() => Object.keys(out.channels).length > 0, "channels");
  for (const step of steps) {
    let result = null;
    if (step.op === "subscribe") {
      const topics = step.topics === "all" ? Object.keys(out.channels) : step.topics;
      for (const topic of topics) {
        if (step.await) await waitFor(() => topic in out.channels, `channel ${topic}`);
        const channel = out.channels[topic];
        if (!channel) fail(`no channel ${topic}; advertised: ${Object.keys(out.channels)}`);
        const id = client.subscribe(channel.id);
        subscriptions.set(id, channelsById.get(channel.id));
        if (step.decode === false) countOnly.add(id);
      }
      result = topics;
    } else if (step.op === "wait") {
      const from = step.after ?? 0;
      const field = (data, path) => path.split(".").reduce((v, k) => v?.[k], data);
      const matches = (m) => Object.entries(step.match ?? {}).every(
        ([key, value]) => JSON.stringify(field(m.data, key)) === JSON.stringify(value));
      await waitFor(() => (out.messages[step.topic] ?? []).filter(
        (m) => m.step >= from && matches(m)).length >= step.count, `messages on ${step.topic}`);
    } else if (step.op === "get") {
      const id = `get-${callId++}`;
      const pending = answer(id);
      client.getParameters(step.names, id);
      result = await pending;
    } else if (step.op === "set") {
      const id = `set-${callId++}`;
      const pending = answer(id);
      client.setParameters(step.parameters, id);
      result = await pending;
    } else if (step.op === "subscribe_parameters") {
      client.subscribeParameterUpdates(step.names);
    } else if (step.op === "call") {
      await waitFor(() => step.service in out.services, `service ${step.service}`);
      const id = callId++;
      const pending = answer(id);
      client.sendServiceCallRequest({
        serviceId: out.services[step.service].id, callId: id, encoding: "json",
        data: new Uint8Array(new TextEncoder().encode(JSON.stringify(step.request ?? {}))),
      });
      result = await pending;
    } else if (step.op === "playback") {
      // PlaybackControlRequest: opcode 3, command, speed f32, had seek, seek u64, request id
      const requestId = `playback-${callId++}`;
      const id = new TextEncoder().encode(requestId);
      const buffer = new ArrayBuffer(1 + 1 + 4 + 1 + 8 + 4 + id.length);
      const view = new DataView(buffer);
      view.setUint8(0, 3);
      view.setUint8(1, step.command === "pause" ? 1 : 0);
      view.setFloat32(2, step.speed ?? 1, true);
      view.setUint8(6, step.seek == null ? 0 : 1);
      view.setBigUint64(7, BigInt(step.seek ?? 0), true);
      view.setUint32(15, id.length, true);
      new Uint8Array(buffer, 19).set(id);
      ws.send(buffer);
      await waitFor(() => out.playbackStates.some((s) => s.requestId === requestId),
        "playback state");
      result = out.playbackStates.find((s) => s.requestId === requestId);
    } else if (step.op === "stall") {
      // stop reading: the server's writes pile up in the socket until it is killed
      clearTimeout(timer);
      ws._socket.pause();
      process.stderr.write("stalled\n");
      await new Promise(() => {});
    } else if (step.op === "wait_count") {
      await waitFor(() => (out.counts[step.topic] ?? 0) >= step.count, `count on ${step.topic}`);
    } else if (step.op === "pause") {
      ws._socket.pause();
      await new Promise((resolve) => setTimeout(resolve, step.ms));
      ws._socket.resume();
    } else if (step.op === "quiet") {
      lastMessageAt = Date.now();
      await new Promise((resolve) => {
        const check = () => (Date.now() - lastMessageAt >= step.ms ? resolve()
          : setTimeout(check, 50));
        check();
      });
    } else if (step.op === "sleep") {
      await new Promise((resolve) => setTimeout(resolve, step.ms));
    } else {
      fail(`unknown step ${JSON.stringify(step)}`);
    }
    out.results.push(result);
    stepsDone += 1;
  }
  clearTimeout(timer);
  client.close();
  process.stdout.write(JSON.stringify(out), () => process.exit(0));
}

run().catch((error) => fail(error?.stack ?? error));
