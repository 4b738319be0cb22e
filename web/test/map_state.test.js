// The browser map state against real Draco geometry (encoded and decoded with npm draco3d,
// attribute unique ids as the server writes them) and the replica rule of map_replica.h.
import { beforeAll, describe, expect, it } from "vitest";
import draco3d from "draco3d";
import { decodeDraco } from "../src/draco_decode.js";
import { MapState } from "../src/map_state.js";

let encoder, decoder;
beforeAll(async () => {
  encoder = await draco3d.createEncoderModule({});
  decoder = await draco3d.createDecoderModule({});
});

// A Draco mesh of `polygons` triangles (one per polygon) with label and polygon id
// attributes, as the server's KIND_POLYGON_MESH chunk carries.
function dracoMesh(polygons) {
  const builder = new encoder.MeshBuilder();
  const mesh = new encoder.Mesh();
  const positions = [], labels = [], ids = [], indices = [];
  polygons.forEach(({ id, label, origin }, p) => {
    const [x, y, z] = origin;
    positions.push(x, y, z, x + 0.1, y, z, x, y + 0.1, z);
    labels.push(label, label, label);
    ids.push(id, id, id);
    indices.push(3 * p, 3 * p + 1, 3 * p + 2);
  });
  builder.AddFacesToMesh(mesh, polygons.length, new Uint32Array(indices));
  const n = positions.length / 3;
  builder.AddFloatAttributeToMesh(mesh, encoder.POSITION, n, 3, new Float32Array(positions));
  builder.AddUInt8Attribute(mesh, encoder.GENERIC, n, 1, new Uint8Array(labels));
  builder.AddUInt32Attribute(mesh, encoder.GENERIC, n, 1, new Uint32Array(ids));
  const e = new encoder.Encoder();
  e.SetAttributeQuantization(encoder.POSITION, 12);
  const out = new encoder.DracoInt8Array();
  const length = e.EncodeMeshToDracoBuffer(mesh, out);
  const bytes = new Uint8Array(length);
  for (let i = 0; i < length; ++i) bytes[i] = out.GetValue(i) & 0xff;
  [out, e, mesh, builder].forEach((o) => encoder.destroy(o));
  return bytes;
}

// A chunk of block (0,0,0) naming cells by bit; polygons as above.
function chunk(bits, polygons) {
  const cellMask = new Uint8Array(8);
  for (const b of bits) cellMask[b >> 3] |= 1 << (b & 7);
  return { kind: 1, blockCells: 4, cellMask, block: { x: 0, y: 0, z: 0 }, data: dracoMesh(polygons), polygonCount: polygons.length, pointCount: 0 };
}

const decode = async (c) => decodeDraco(decoder, new Int8Array(c.data.buffer, c.data.byteOffset, c.data.byteLength));

describe("decodeDraco", () => {
  it("reads positions, labels, polygon ids and triangles by unique id", async () => {
    const g = await decode(chunk([0], [{ id: 7, label: 1, origin: [1, 2, 0] }, { id: 9, label: 2, origin: [1.2, 2, 0.3] }]));
    expect(g.mesh).toBe(true);
    expect(g.index.length).toBe(6);
    expect([...new Set(g.polygonIds)].sort()).toEqual([7, 9]);
    expect([...new Set(g.labels)].sort()).toEqual([1, 2]);
    const xs = [];
    for (let i = 0; i < g.positions.length; i += 3) xs.push(g.positions[i]);
    expect(Math.min(...xs)).toBeCloseTo(1, 2);
  });

  it("names a corrupt chunk", () => {
    expect(() => decodeDraco(decoder, new Int8Array([1, 2, 3, 4]))).toThrow(/geometry chunk/);
  });
});

describe("MapState", () => {
  it("applies deltas in order: chunks replace what their cells held, removed cells go", async () => {
    const changes = [];
    const map = new MapState(decode, (change) => changes.push(change));
    await map.apply({ fromVersion: 0n, toVersion: 3n, fullSnapshot: true, moreFollows: false, removedCells: [],
      chunks: [chunk([0, 1], [{ id: 1, label: 1, origin: [0, 0, 0] }, { id: 2, label: 1, origin: [0.1, 0, 0] }])] });
    expect(map.version).toBe(3n);
    expect(map.cellCount).toBe(2);
    expect(map.polygonCount).toBe(2);
    // Cell 1 changes: the server resends the block, naming cell 1 and removing cell 0.
    await map.apply({ fromVersion: 3n, toVersion: 5n, fullSnapshot: false, moreFollows: false,
      removedCells: [{ x: 0, y: 0, z: 0 }], chunks: [chunk([1], [{ id: 3, label: 2, origin: [0.1, 0, 0] }])] });
    expect(map.version).toBe(5n);
    expect(map.cellCount).toBe(1);
    expect(map.polygonCount).toBe(1);
    expect(changes[1].removed.length).toBe(1);
    expect(changes[1].added.length).toBe(1);
  });

  it("refuses a delta that does not follow, and keeps its map", async () => {
    const map = new MapState(decode);
    await map.apply({ fromVersion: 0n, toVersion: 2n, fullSnapshot: true, moreFollows: false, removedCells: [],
      chunks: [chunk([3], [{ id: 1, label: 1, origin: [0.3, 0, 0] }])] });
    await expect(map.apply({ fromVersion: 7n, toVersion: 9n, fullSnapshot: false, moreFollows: false, removedCells: [], chunks: [] }))
      .rejects.toThrow(/does not follow version 2/);
    expect(map.version).toBe(2n);
    expect(map.cellCount).toBe(1);
  });

  it("keeps a budget-cut sequence at its starting version until the last delta", async () => {
    const map = new MapState(decode);
    await map.apply({ fromVersion: 0n, toVersion: 4n, fullSnapshot: true, moreFollows: true, removedCells: [],
      chunks: [chunk([0], [{ id: 1, label: 1, origin: [0, 0, 0] }])] });
    expect(map.complete).toBe(false);
    expect(map.version).toBe(0n);
    await map.apply({ fromVersion: 0n, toVersion: 4n, fullSnapshot: false, moreFollows: false, removedCells: [],
      chunks: [chunk([2], [{ id: 2, label: 2, origin: [0.2, 0, 0] }])] });
    expect(map.complete).toBe(true);
    expect(map.version).toBe(4n);
    expect(map.cellCount).toBe(2);
  });

  it("applies in arrival order however long decoding takes", async () => {
    let slow = true;
    const map = new MapState(async (c) => {
      const wait = slow ? 50 : 0;
      slow = false;
      await new Promise((r) => setTimeout(r, wait));
      return decode(c);
    });
    const first = map.apply({ fromVersion: 0n, toVersion: 1n, fullSnapshot: true, moreFollows: false, removedCells: [],
      chunks: [chunk([0], [{ id: 1, label: 1, origin: [0, 0, 0] }])] });
    const second = map.apply({ fromVersion: 1n, toVersion: 2n, fullSnapshot: false, moreFollows: false, removedCells: [],
      chunks: [chunk([0, 1], [{ id: 2, label: 1, origin: [0.1, 0, 0] }])] });
    await Promise.all([first, second]);
    expect(map.version).toBe(2n);
    // In order, the second chunk replaced the first; reversed, the first would have
    // replaced the second and left one cell.
    expect(map.cellCount).toBe(2);
  });
});
