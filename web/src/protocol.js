// The flatland.v1 wire protocol in the browser: ClientMessage / ServerMessage envelopes
// (generated from proto/ by protoc-gen-es at build time), label and gait names and colours.
import { create, fromBinary, toBinary } from "@bufbuild/protobuf";
import {
  ClientMessageSchema,
  ServerMessageSchema,
  Gait,
  Label,
  RobotFeedback_State as FeedbackState,
  RobotLinkState,
} from "./gen/flatland/v1/flatland_pb.js";

export { Gait, Label, RobotLinkState };
export const SUBPROTOCOL = "flatland.v1";

// The paper's colours (JFR 2009): ground green, level yellow, vertical red, stairs purple,
// unknown grey; ramp blue (Flatland).
export const LABEL_COLORS = {
  [Label.GROUND]: [40, 180, 60],
  [Label.LEVEL]: [230, 210, 40],
  [Label.VERTICAL]: [210, 50, 40],
  [Label.STAIRS]: [140, 60, 200],
  [Label.UNKNOWN]: [150, 150, 150],
  [Label.RAMP]: [40, 160, 220],
};
export const LABEL_NAMES = {
  [Label.GROUND]: "ground",
  [Label.LEVEL]: "level",
  [Label.VERTICAL]: "vertical",
  [Label.STAIRS]: "stairs",
  [Label.UNKNOWN]: "unknown",
  [Label.RAMP]: "ramp",
};
export const GAIT_NAMES = {
  [Gait.FAST_WALK]: "fast walk",
  [Gait.SLOW_WALK]: "slow walk",
  [Gait.TURN_IN_PLACE]: "turn in place",
  [Gait.STAIR_CLIMB]: "stair climb",
  [Gait.OBSTACLE_CLIMB]: "obstacle climb",
};
export const GAIT_COLORS = {
  [Gait.FAST_WALK]: 0x00d0ff,
  [Gait.SLOW_WALK]: 0x3070ff,
  [Gait.TURN_IN_PLACE]: 0xffffff,
  [Gait.STAIR_CLIMB]: 0xff40c0,
  [Gait.OBSTACLE_CLIMB]: 0xff8000,
};

const FEEDBACK_NAMES = {
  [FeedbackState.IDLE]: "idle",
  [FeedbackState.EXECUTING]: "executing",
  [FeedbackState.REACHED]: "reached",
  [FeedbackState.BLOCKED]: "blocked",
  [FeedbackState.ESTOPPED]: "e-stopped",
};

// One line on the robot for the panel: its link (a recording has none), what it reports
// doing, its tracking, and why it is stopped.
export function robotText(state) {
  const parts = [];
  if (state.robotLink === RobotLinkState.ROBOT_LINK_OFFLINE) return "robot offline";
  if (state.robotLink === RobotLinkState.ROBOT_LINK_ONLINE) {
    const doing = state.feedback ? FEEDBACK_NAMES[state.feedback.state] : undefined;
    parts.push(doing ? `online, ${doing}` : "online");
  } else {
    parts.push("recording");
  }
  parts.push(`tracking ${state.tracking}`);
  if (state.stopped) parts.push(`stopped: ${state.stopReason}`);
  return `robot: ${parts.join(" · ")}`;
}

export function labelColor(label) {
  return LABEL_COLORS[label] ?? LABEL_COLORS[Label.UNKNOWN];
}

// Numbers this side's messages; every message carries its sequence and send time.
export class Envelope {
  constructor() {
    this.seq = 0n;
  }

  // `body` is {case: "subscribe" | "planRequest" | "teleop", value: {...}}. Returns
  // {bytes, seq}.
  encode(body) {
    this.seq += 1n;
    const message = create(ClientMessageSchema, {
      header: { seq: this.seq, sentUnixUs: BigInt(Date.now()) * 1000n },
      body,
    });
    return { bytes: toBinary(ClientMessageSchema, message), seq: this.seq };
  }
}

export function decodeServerMessage(bytes) {
  return fromBinary(ServerMessageSchema, bytes);
}

// Cell keys of a chunk: its block and the bits of cell_mask (bit i = x + n (y + n z) is bit
// i % 8 of byte i / 8).
export function chunkCells(chunk) {
  const n = chunk.blockCells;
  if (n < 1 || n > 8) throw new Error(`geometry chunk has block_cells ${n}, outside [1, 8]`);
  const mask = chunk.cellMask;
  if (mask.length !== Math.ceil((n * n * n) / 8)) throw new Error(`geometry chunk's cell mask has ${mask.length} bytes`);
  const cells = [];
  const base = chunk.block ?? { x: 0, y: 0, z: 0 };
  for (let i = 0; i < n * n * n; ++i) {
    if ((mask[i >> 3] >> (i & 7)) & 1) {
      const x = base.x * n + (i % n);
      const y = base.y * n + (Math.floor(i / n) % n);
      const z = base.z * n + Math.floor(i / (n * n));
      cells.push(`${x},${y},${z}`);
    }
  }
  return cells;
}
