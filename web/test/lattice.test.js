// The browser's lattice polygon and point decoders against codes written by the server's
// encoders (fixtures/lattice_chunks.json, kept current by streaming_test's
// LatticeCodeTest.BrowserFixtureHoldsWhatTheEncoderWrites): every polygon back with its id,
// label and vertices within half a lattice step, every point with its colour and label and
// within half a step, the cells the code names, and damaged codes refused with a named error.
import { readFileSync } from "node:fs";
import { describe, expect, it } from "vitest";
import { decodeLattice } from "../src/lattice_decode.js";
import { decodeLatticePoints } from "../src/lattice_point_decode.js";

const fixture = JSON.parse(readFileSync(new URL("./fixtures/lattice_chunks.json", import.meta.url)));

const bytesOf = (hex) => Uint8Array.from(hex.match(/../g).map((h) => parseInt(h, 16)));

function chunkOf(stored, data = null) {
  const [x, y, z] = stored.block;
  return {
    block: { x, y, z },
    blockCells: stored.block_cells,
    data: data ?? bytesOf(stored.data_hex),
    quantisationM: stored.quantisation_m,
    cellSteps: stored.cell_steps,
    polygonCount: stored.polygon_count,
  };
}

function pointChunkOf(stored, data = null) {
  return { ...chunkOf(stored, data ?? bytesOf(stored.point_data_hex)), polygonCount: 0, pointCount: stored.point_count };
}

// The decoded polygons by id: {label, vertices: [[x, y, z], ...]}.
function polygonsById(g) {
  const byId = new Map();
  for (let i = 0; i < g.polygonIds.length; ++i) {
    const id = g.polygonIds[i];
    if (!byId.has(id)) byId.set(id, { label: g.labels[i], vertices: [] });
    byId.get(id).vertices.push([g.positions[3 * i], g.positions[3 * i + 1], g.positions[3 * i + 2]]);
  }
  return byId;
}

const near = (a, b, step) => a.every((c, k) => Math.abs(c - b[k]) <= step / 2 + 1e-4);

describe("decodeLattice", () => {
  it("decodes the encoder's chunks to the original polygons within half a step", () => {
    let polygons = 0;
    for (const stored of fixture.chunks) {
      const g = decodeLattice(chunkOf(stored));
      expect(g.cells.sort()).toEqual(stored.cells.map((c) => c.key.join(",")).sort());
      const byId = polygonsById(g);
      for (const cell of stored.cells) {
        for (const original of cell.polygons) {
          const got = byId.get(original.id);
          expect(got, `polygon ${original.id}`).toBeDefined();
          expect(got.label).toBe(original.label);
          for (const v of original.vertices) expect(got.vertices.some((w) => near(v, w, stored.quantisation_m))).toBe(true);
          for (const w of got.vertices) expect(original.vertices.some((v) => near(v, w, stored.quantisation_m))).toBe(true);
          ++polygons;
        }
      }
      expect(byId.size).toBe(stored.polygon_count);
      // Triangle fans: (vertices - 2) triangles per polygon.
      let triangles = 0;
      for (const p of byId.values()) triangles += p.vertices.length - 2;
      expect(g.index.length).toBe(3 * triangles);
    }
    expect(polygons).toBeGreaterThan(50);
  });

  it("refuses truncated and miscounted codes with a named error", () => {
    const stored = fixture.chunks[1];
    const full = chunkOf(stored);
    for (let length = 0; length < full.data.length; ++length) {
      expect(() => decodeLattice(chunkOf(stored, full.data.slice(0, length)))).toThrow(/lattice polygon chunk/);
    }
    expect(() => decodeLattice({ ...full, polygonCount: full.polygonCount + 1 })).toThrow(/declares/);
    expect(() => decodeLattice({ ...full, cellSteps: 0 })).toThrow(/cell_steps/);
  });

  it("never fails uncontrolled on flipped bytes", () => {
    const stored = fixture.chunks[2];
    const full = chunkOf(stored);
    let seed = 7;
    const random = () => (seed = (seed * 1103515245 + 12345) % 2 ** 31) / 2 ** 31;
    for (let trial = 0; trial < 500; ++trial) {
      const data = full.data.slice();
      data[Math.floor(random() * data.length)] ^= 1 + Math.floor(random() * 255);
      try {
        decodeLattice(chunkOf(stored, data));
      } catch (error) {
        expect(error.message).toMatch(/^lattice polygon chunk: /);
      }
    }
  });
});

describe("decodeLatticePoints", () => {
  it("decodes the encoder's chunks to the original points, colours and labels", () => {
    let points = 0;
    for (const stored of fixture.chunks) {
      const g = decodeLatticePoints(pointChunkOf(stored));
      expect(g.mesh).toBe(false);
      expect(g.cells.sort()).toEqual(stored.cells.map((c) => c.key.join(",")).sort());
      expect(g.labels.length).toBe(stored.point_count);
      const unmatched = new Set(Array.from({ length: g.labels.length }, (_, i) => i));
      for (const cell of stored.cells) {
        for (const original of cell.points) {
          const match = [...unmatched].find(
            (i) =>
              g.labels[i] === original.label &&
              [0, 1, 2].every((k) => g.colors[3 * i + k] === original.rgb[k]) &&
              near(original.position, [g.positions[3 * i], g.positions[3 * i + 1], g.positions[3 * i + 2]], stored.quantisation_m),
          );
          expect(match, `point ${original.position}`).toBeDefined();
          unmatched.delete(match);
          ++points;
        }
      }
      expect(unmatched.size).toBe(0);
    }
    expect(points).toBeGreaterThan(500);
  });

  it("refuses truncated and miscounted codes with a named error", () => {
    const stored = fixture.chunks[1];
    const full = pointChunkOf(stored);
    for (let length = 0; length < full.data.length; ++length) {
      expect(() => decodeLatticePoints(pointChunkOf(stored, full.data.slice(0, length)))).toThrow(/lattice point chunk/);
    }
    expect(() => decodeLatticePoints({ ...full, pointCount: full.pointCount + 1 })).toThrow(/declares/);
    expect(() => decodeLatticePoints({ ...full, cellSteps: 100 })).toThrow(/cell_steps/);
  });

  it("never fails uncontrolled on flipped bytes", () => {
    const full = pointChunkOf(fixture.chunks[2]);
    let seed = 11;
    const random = () => (seed = (seed * 1103515245 + 12345) % 2 ** 31) / 2 ** 31;
    for (let trial = 0; trial < 500; ++trial) {
      const data = full.data.slice();
      data[Math.floor(random() * data.length)] ^= 1 + Math.floor(random() * 255);
      try {
        decodeLatticePoints({ ...full, data });
      } catch (error) {
        expect(error.message).toMatch(/^lattice point chunk: /);
      }
    }
  });
});
