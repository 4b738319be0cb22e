import { describe, expect, it } from "vitest";
import { create, fromBinary, toBinary } from "@bufbuild/protobuf";
import { ClientMessageSchema, ServerMessageSchema } from "../src/gen/flatland/v1/flatland_pb.js";
import { chunkCells, decodeServerMessage, Envelope, RobotLinkState, robotText } from "../src/protocol.js";

describe("Envelope", () => {
  it("numbers messages and stamps their send time", () => {
    const envelope = new Envelope();
    const first = envelope.encode({ case: "subscribe", value: { budgetBytesPerS: 16000n, viewMode: 3 } });
    const second = envelope.encode({ case: "teleop", value: { controlToken: "t", intent: { case: "stop", value: true } } });
    expect(second.seq).toBe(first.seq + 1n);
    const decoded = fromBinary(ClientMessageSchema, second.bytes);
    expect(decoded.header.seq).toBe(2n);
    expect(Number(decoded.header.sentUnixUs / 1000n)).toBeGreaterThan(Date.now() - 5000);
    expect(decoded.body.case).toBe("teleop");
    expect(decoded.body.value.intent).toEqual({ case: "stop", value: true });
    const subscribe = fromBinary(ClientMessageSchema, first.bytes).body.value;
    expect(subscribe.budgetBytesPerS).toBe(16000n);
  });

  it("decodes server messages", () => {
    const bytes = toBinary(
      ServerMessageSchema,
      create(ServerMessageSchema, { body: { case: "hello", value: { protocol: "flatland.v1", blockCells: 4 } } }),
    );
    const message = decodeServerMessage(bytes);
    expect(message.body.case).toBe("hello");
    expect(message.body.value.blockCells).toBe(4);
  });
});

describe("chunkCells", () => {
  it("expands the cell mask of a block, negative blocks included", () => {
    const cellMask = new Uint8Array(8);
    cellMask[0] = 0b100001; // bits 0 and 5
    cellMask[7] = 0x80; // bit 63
    const cells = chunkCells({ blockCells: 4, cellMask, block: { x: -1, y: 2, z: 0 } });
    // bit 0: offset (0,0,0); bit 5: (1,1,0); bit 63: (3,3,3); block (-1,2,0) starts at cell (-4,8,0)
    expect(cells).toEqual(["-4,8,0", "-3,9,0", "-1,11,3"]);
  });

  it("refuses a block edge outside [1, 4]", () => {
    expect(() => chunkCells({ blockCells: 9, cellMask: new Uint8Array(92), block: { x: 0, y: 0, z: 0 } })).toThrow(/block_cells 9/);
    expect(() => chunkCells({ blockCells: 4, cellMask: new Uint8Array(2), block: { x: 0, y: 0, z: 0 } })).toThrow(/2 bytes/);
  });
});

describe("robotText", () => {
  it("says whether the robot is offline, what it does and why it is stopped", () => {
    expect(robotText({ robotLink: RobotLinkState.ROBOT_LINK_OFFLINE, tracking: "ok" })).toBe("robot offline");
    expect(robotText({ robotLink: RobotLinkState.ROBOT_LINK_NONE, tracking: "ok", stopped: true, stopReason: "no controller" }))
      .toBe("robot: recording · tracking ok · stopped: no controller");
    expect(robotText({ robotLink: RobotLinkState.ROBOT_LINK_ONLINE, tracking: "ok", feedback: { state: 2 } }))
      .toBe("robot: online, executing · tracking ok");
  });
});
