// End-to-end test of the Foxglove endpoint with Foxglove's own client (@foxglove/ws-protocol):
// a real flatland-server maps synthetic:two_level with service.foxglove_enabled; the client
// subscribes to every advertised channel and decodes each message with the schema the server
// advertised (a protobuf FileDescriptorSet), which must also validate against Foxglove's
// published JSON schema of that type (@foxglove/schemas). Checks:
// - the polygons rebuilt from the map channel's triangle lists equal the map's own (its PLY
//   export: every polygon, its label and its vertices), and the surfel cloud has every point;
// - the robot's transform is where the plan starts, and a plan a flatland.v1 client asks for
//   shows on the plan channel, waypoint for waypoint, in its gaits' colours;
// - the camera channel carries JPEG views;
// - a malformed message, an unknown op, an unknown channel and a binary frame each get a
//   status naming what was wrong, and the stream goes on; the wrong subprotocol is refused.
//   node e2e/foxglove.js --server BUILD/bin/flatland-server --root SOURCE_DIR
import { create, createFileRegistry, fromBinary, toBinary, toJson } from "@bufbuild/protobuf";
import { FileDescriptorSetSchema } from "@bufbuild/protobuf/wkt";
import jsonSchemas from "@foxglove/schemas/jsonschema.js";
import wsProtocol from "@foxglove/ws-protocol";
import Ajv from "ajv";
import WebSocket from "ws";

import { ClientMessageSchema, ServerMessageSchema } from "../src/gen/flatland/v1/flatland_pb.js";
import { GAIT_COLORS, LABEL_COLORS, Label, SUBPROTOCOL } from "../src/protocol.js";
import { fail, parseArgs, startServer, stopServer, waitFor } from "./server.js";

const { FoxgloveClient } = wsProtocol;
const args = parseArgs(process.argv.slice(2));
const FRAMES = 150;

// A decoded message as Foxglove's JSON schemas have it: times as {sec, nsec}.
function foxgloveJson(desc, message) {
  const json = toJson(desc, message, { useProtoFieldName: true, enumAsInteger: true, alwaysEmitImplicit: true });
  const time = (text) => {
    const [whole, fraction = ""] = text.replace("Z", "").split(".");
    return { sec: Math.floor(Date.parse(`${whole}Z`) / 1000), nsec: Number(fraction.padEnd(9, "0")) };
  };
  const duration = (text) => {
    const seconds = Number(text.replace("s", ""));
    return { sec: Math.trunc(seconds), nsec: Math.round((seconds % 1) * 1e9) };
  };
  const walk = (value) => {
    if (Array.isArray(value)) return value.forEach(walk);
    if (value === null || typeof value !== "object") return;
    for (const [key, v] of Object.entries(value)) {
      if (key === "timestamp" && typeof v === "string") value[key] = time(v);
      else if (key === "lifetime" && typeof v === "string") value[key] = duration(v);
      else walk(v);
    }
  };
  walk(json);
  return json;
}

const colorKey = (c) => [c.r, c.g, c.b].map((v) => Math.round(v * 255)).join(",");
const rgbKey = (rgb) => (Array.isArray(rgb) ? rgb : [(rgb >> 16) & 255, (rgb >> 8) & 255, rgb & 255]).join(",");
const labelOfColor = new Map(Object.entries(LABEL_COLORS).map(([label, rgb]) => [rgbKey(rgb), Number(label)]));
const LABEL_BY_NAME = { ground: Label.GROUND, level: Label.LEVEL, vertical: Label.VERTICAL, stairs: Label.STAIRS, unknown: Label.UNKNOWN, ramp: Label.RAMP };
const polygonKey = (label, vertices) => `${label}:${vertices.map((v) => v.map((x) => x.toFixed(5)).join(" ")).join("|")}`;

// The polygons of a map block entity: each triangle list's fans, one per polygon.
function entityPolygons(entity) {
  const labels = entity.metadata.filter((m) => m.key.endsWith(" polygon ids"));
  if (labels.length !== entity.triangles.length) fail(`entity ${entity.id}: ${entity.triangles.length} triangle lists, ${labels.length} id lists`);
  const polygons = [];
  entity.triangles.forEach((list, i) => {
    const label = LABEL_BY_NAME[labels[i].key.replace(" polygon ids", "")];
    if (labelOfColor.get(colorKey(list.color)) !== label) fail(`entity ${entity.id}: ${labels[i].key} drawn in ${colorKey(list.color)}`);
    const fans = [];
    for (let t = 0; t < list.indices.length; t += 3) {
      const [a, b, c] = list.indices.slice(t, t + 3);
      const fan = fans[fans.length - 1];
      if (fan && fan[0] === a && fan[fan.length - 1] === b) fan.push(c);
      else fans.push([a, b, c]);
    }
    const ids = labels[i].value.split(",");
    if (fans.length !== ids.length) fail(`entity ${entity.id}: ${fans.length} ${labels[i].key.replace(" ids", "")} drawn, ${ids.length} named`);
    for (const fan of fans) polygons.push({ label, vertices: fan.map((k) => [list.points[k].x, list.points[k].y, list.points[k].z]) });
  });
  return polygons;
}

// The map's polygons from its binary PLY export: one face per polygon, vertex label property.
function plyPolygons(bytes) {
  const text = new TextDecoder().decode(bytes.subarray(0, 4096));
  const headerEnd = text.indexOf("end_header\n") + "end_header\n".length;
  const version = Number(/comment Flatland polygon map, version (\d+)/.exec(text)[1]);
  const vertexCount = Number(/element vertex (\d+)/.exec(text)[1]);
  const faceCount = Number(/element face (\d+)/.exec(text)[1]);
  const view = new DataView(bytes.buffer, bytes.byteOffset + headerEnd);
  const vertices = [];
  for (let i = 0; i < vertexCount; ++i) {
    const o = i * 16;
    vertices.push({ xyz: [view.getFloat32(o, true), view.getFloat32(o + 4, true), view.getFloat32(o + 8, true)], label: view.getUint8(o + 15) });
  }
  const polygons = [];
  let o = vertexCount * 16;
  for (let f = 0; f < faceCount; ++f) {
    const n = view.getUint8(o);
    const face = [];
    for (let k = 0; k < n; ++k) face.push(vertices[view.getInt32(o + 1 + 4 * k, true)]);
    o += 1 + 4 * n;
    polygons.push({ label: face[0].label, vertices: face.map((v) => v.xyz) });
  }
  return { version, polygons };
}

async function status(port) {
  return (await fetch(`http://127.0.0.1:${port}/api/v1/status`)).json();
}

// Asks for a plan over flatland.v1 (so that it is broadcast to every viewer); resolves to it.
function requestPlan(port, goal) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(`ws://127.0.0.1:${port}/ws`, [SUBPROTOCOL]);
    ws.binaryType = "nodebuffer";
    ws.on("open", () => {
      const message = create(ClientMessageSchema, { header: { seq: 1n }, body: { case: "planRequest", value: { goal, aggressiveness: 0.5 } } });
      ws.send(toBinary(ClientMessageSchema, message));
    });
    ws.on("message", (data) => {
      const message = fromBinary(ServerMessageSchema, new Uint8Array(data));
      if (message.body.case === "plan" && message.body.value.requestSeq === 1n) {
        ws.close();
        resolve(message.body.value);
      } else if (message.body.case === "error") {
        ws.close();
        reject(new Error(`plan request: ${message.body.value.message}`));
      }
    });
    ws.on("error", reject);
  });
}

const { server, port, foxglovePort } = await startServer(args.server, args.root, 0, [
  "--set", "service.foxglove_enabled=true", "--set", "service.foxglove_port=0", "--set", "source.realtime=false",
  "--source", "synthetic:two_level", "--max-frames", String(FRAMES),
]);
let exitCode = 0;
try {
  // The wrong subprotocol is refused before the upgrade.
  const refused = await new Promise((resolve) => {
    const ws = new WebSocket(`ws://127.0.0.1:${foxglovePort}/`, ["flatland.v1"]);
    ws.on("unexpected-response", (_request, response) => resolve(response.statusCode));
    ws.on("open", () => resolve("open"));
    ws.on("error", () => resolve("error"));
  });
  if (refused !== 400) fail(`a flatland.v1 upgrade on the Foxglove port got ${refused}, not 400`);

  const ws = new WebSocket(`ws://127.0.0.1:${foxglovePort}/`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const ajv = new Ajv({ strict: false, allErrors: true });
  const channels = new Map(); // subscription id -> {topic, desc, validate}
  const received = new Map(); // topic -> count
  const statuses = [];
  const entities = new Map(); // block id -> entity
  // A failure inside a handler is kept and thrown by the next wait.
  let handlerError = null;
  const handler = (f) => (...a) => {
    try {
      f(...a);
    } catch (error) {
      handlerError ??= error;
    }
  };
  const until = (what, check, timeoutMs) => waitFor(what, () => {
    if (handlerError) throw handlerError;
    return check();
  }, timeoutMs);
  let serverInfo = null, surfels = null, transform = null, plan = null, camera = null, mapVersion = 0;
  client.on("serverInfo", (info) => (serverInfo = info));
  client.on("status", (s) => statuses.push(s));
  client.on("error", handler((e) => fail(`Foxglove client: ${e.message ?? e}`)));
  client.on("advertise", handler((advertised) => {
    for (const channel of advertised) {
      if (channel.encoding !== "protobuf") fail(`channel ${channel.topic}: encoding ${channel.encoding}`);
      const registry = createFileRegistry(fromBinary(FileDescriptorSetSchema, Buffer.from(channel.schema, "base64")));
      const desc = registry.getMessage(channel.schemaName);
      if (!desc) fail(`channel ${channel.topic}: ${channel.schemaName} is not in its schema`);
      const published = jsonSchemas[channel.schemaName.replace("foxglove.", "")];
      if (!published) fail(`channel ${channel.topic}: ${channel.schemaName} is not a Foxglove schema`);
      channels.set(client.subscribe(channel.id), { topic: channel.topic, desc, validate: ajv.compile(published) });
    }
  }));
  client.on("message", handler(({ subscriptionId, data }) => {
    const channel = channels.get(subscriptionId);
    const message = fromBinary(channel.desc, new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    const json = foxgloveJson(channel.desc, message);
    if (!channel.validate(json)) fail(`${channel.topic}: not a valid ${channel.desc.typeName}: ${ajv.errorsText(channel.validate.errors)}`);
    received.set(channel.topic, (received.get(channel.topic) ?? 0) + 1);
    if (channel.topic === "/flatland/map") {
      for (const d of json.deletions) entities.delete(d.id);
      for (const e of json.entities) {
        entities.set(e.id, e);
        mapVersion = Math.max(mapVersion, Number(e.metadata.find((m) => m.key === "map_version").value));
      }
    } else if (channel.topic === "/flatland/surfels") surfels = json;
    else if (channel.topic === "/tf") transform = json;
    else if (channel.topic === "/flatland/plan") plan = json;
    else if (channel.topic === "/flatland/camera") camera = json;
  }));

  await until("serverInfo and five channels", () => serverInfo && channels.size === 5);
  const topics = [...channels.values()].map((c) => `${c.topic} (${c.desc.typeName})`);
  console.log(`foxglove: ${serverInfo.name}; channels ${topics.join(", ")}`);

  // The map once the source has ended and every block has come.
  const final = await until(`the ${FRAMES} frames mapped`, async () => {
    const s = await status(port);
    return s.frames_processed >= FRAMES && s.map.version > 0 && s;
  }, 120000);
  const ply = plyPolygons(new Uint8Array(await (await fetch(`http://127.0.0.1:${port}/api/v1/map?format=ply`)).arrayBuffer()));
  if (ply.version !== final.map.version) fail(`the PLY export is at version ${ply.version}, the map at ${final.map.version}`);
  if (ply.polygons.length !== final.map.polygons) fail(`the PLY has ${ply.polygons.length} polygons, the status ${final.map.polygons}`);
  // Polygons of the map the Foxglove map lacks, and polygons it has beyond the map's.
  const difference = () => {
    const shown = new Map();
    for (const p of [...entities.values()].flatMap(entityPolygons)) {
      const key = polygonKey(p.label, p.vertices);
      shown.set(key, (shown.get(key) ?? 0) + 1);
    }
    let missing = 0;
    for (const p of ply.polygons) {
      const key = polygonKey(p.label, p.vertices);
      if (shown.get(key)) shown.set(key, shown.get(key) - 1);
      else missing += 1;
    }
    return { missing, extra: [...shown.values()].reduce((a, b) => a + b, 0) };
  };
  let diff = null;
  try {
    await until("the Foxglove map to equal the map", () => {
      diff = difference();
      return diff.missing === 0 && diff.extra === 0;
    }, 30000);
  } catch (error) {
    fail(`${error.message}: ${diff?.missing} polygons missing, ${diff?.extra} extra`);
  }
  console.log(`map: version ${final.map.version}, ${ply.polygons.length} polygons in the PLY export, all rebuilt from ` +
    `${entities.size} block entities (newest map_version ${mapVersion}), none extra`);

  await until("the surfels of the final map", () => surfels && surfels.data.length > 0 &&
    Buffer.from(surfels.data, "base64").length / surfels.point_stride === final.map.points, 10000);
  console.log(`surfels: ${final.map.points} points, ${surfels.fields.map((f) => f.name).join(" ")}`);

  await until("the robot's transform", () => transform, 5000);
  const t = transform.translation;
  if (transform.parent_frame_id !== "map" || transform.child_frame_id !== "base_link") fail(`transform ${transform.parent_frame_id} -> ${transform.child_frame_id}`);
  const asked = await requestPlan(port, { x: t.x + 1.0, y: t.y, z: t.z });
  await until(`plan ${asked.planId} on the plan channel`, () => plan?.entities[0]?.metadata.some((m) => m.key === "plan_id" && m.value === String(asked.planId)), 10000);
  const lines = plan.entities[0].lines;
  if (lines.length !== asked.segments.length) fail(`${lines.length} plan lines for ${asked.segments.length} segments`);
  asked.segments.forEach((segment, i) => {
    if (colorKey(lines[i].color) !== rgbKey(GAIT_COLORS[segment.gait])) fail(`segment ${i}: drawn in ${colorKey(lines[i].color)}`);
    segment.waypoints.forEach((w, k) => {
      const p = lines[i].points[k];
      if (Math.hypot(p.x - w.x, p.y - w.y, p.z - w.z) > 1e-9) fail(`segment ${i} waypoint ${k} at ${JSON.stringify(p)}, planned ${w.x} ${w.y} ${w.z}`);
    });
  });
  const start = asked.segments[0].waypoints[0];
  const offset = Math.hypot(start.x - t.x, start.y - t.y);
  if (offset > 1e-6) fail(`the plan starts ${offset} m from the robot's transform`);
  console.log(`plan ${asked.planId}: ${lines.length} line strips, ${lines.reduce((n, l) => n + l.points.length, 0)} points, from the robot's transform`);

  await until("a camera view", () => camera, 10000);
  const jpeg = Buffer.from(camera.data, "base64");
  if (camera.format !== "jpeg" || jpeg[0] !== 0xff || jpeg[1] !== 0xd8) fail(`camera: format ${camera.format}, bytes ${jpeg.subarray(0, 2).toString("hex")}`);

  // Bad input: a status naming it each time, and the stream goes on.
  const bad = [
    ["{not json", /JSON object/],
    [JSON.stringify({ op: "getParameters" }), /getParameters.*not supported/],
    [JSON.stringify({ op: "subscribe", subscriptions: [{ id: 99, channelId: 42 }] }), /no channel 42/],
    [JSON.stringify({ op: "subscribe", subscriptions: "all" }), /must be an array/],
    [new Uint8Array([1, 0, 0, 0, 0]), /clientPublish/],
  ];
  for (const [message, expected] of bad) {
    const before = statuses.length;
    ws.send(message);
    const answer = await until(`a status for ${expected}`, () => statuses.length > before && statuses[statuses.length - 1], 5000);
    if (!expected.test(answer.message)) fail(`status "${answer.message}" does not match ${expected}`);
  }
  const transforms = received.get("/tf");
  await until("transforms after the bad messages", () => received.get("/tf") > transforms, 5000);
  console.log(`bad input: ${bad.length} statuses, each naming the fault; messages received: ` +
    [...received].map(([topic, n]) => `${topic} ${n}`).join(", "));
  client.close();
} catch (error) {
  console.error(`foxglove e2e: ${error.message}`);
  exitCode = 1;
} finally {
  await stopServer(server);
}
process.exit(exitCode);
