// Decodes a KIND_POLYGON_LATTICE chunk: the lattice polygon code of
// server/protocol/lattice_polygon_code.h with the range coder and models of
// server/protocol/range_coder.h, bit for bit. Returns the geometry the scene draws (each polygon
// as a triangle fan) and the cells the chunk names:
// {mesh: true, positions, labels, colors: null, polygonIds, index, cells: ["x,y,z", ...]}.

import { LABEL_COUNT, MAX_LATTICE, RangeDecoder, SignedModel, SymbolModel, UnsignedModel, array, cellAtMaskIndex, decodeNamedCells, models } from "./range_decode.js";

const MAX_POLYGONS_PER_CELL = 64;
const MAX_VERTICES = 256;
const MAX_CELL_STEPS = 1024;
const PLANE_SPAN = 4096;
const SYMBOL_LOW = -4;
const ESCAPE = 31;

function corrupt(what) {
  return new Error(`lattice polygon chunk: ${what}`);
}

function floorDiv(a, b) {
  return Math.floor(a / b); // exact: |a| < 2^40, b > 0
}

// Where vertex i meets the plane of vertices 0..2 along axis a (lattice_polygon_code.cpp onPlane).
function onPlane(q, i, u, v, a) {
  if (i < 3) return null;
  const within = (d) => d >= -PLANE_SPAN && d <= PLANE_SPAN;
  const d1 = [0, 0, 0];
  const d2 = [0, 0, 0];
  for (let k = 0; k < 3; ++k) {
    d1[k] = q[1][k] - q[0][k];
    d2[k] = q[2][k] - q[0][k];
    if (!within(d1[k]) || !within(d2[k])) return null;
  }
  const du = q[i][u] - q[0][u];
  const dv = q[i][v] - q[0][v];
  if (!within(du) || !within(dv)) return null;
  const normal = (k) => d1[(k + 1) % 3] * d2[(k + 2) % 3] - d1[(k + 2) % 3] * d2[(k + 1) % 3];
  let num = -(normal(u) * du + normal(v) * dv);
  let den = normal(a);
  if (den === 0) return null;
  if (den < 0) {
    num = -num;
    den = -den;
  }
  const offset = floorDiv(2 * num + den, 2 * den);
  if (!within(offset)) return null;
  return q[0][a] + offset;
}

// chunk: {block: {x, y, z}, blockCells, data: Uint8Array, quantisationM, cellSteps, polygonCount}.
export function decodeLattice(chunk) {
  const n = chunk.blockCells;
  const step = chunk.quantisationM;
  const cellSteps = chunk.cellSteps;
  if (n < 1 || n > 8) throw corrupt(`block_cells ${n} is outside [1, 8]`);
  if (!(step > 0)) throw corrupt("no positive quantisation step");
  if (cellSteps < 1 || cellSteps > MAX_CELL_STEPS) throw corrupt(`cell_steps ${cellSteps} is out of range`);
  const block = chunk.block ?? { x: 0, y: 0, z: 0 };
  const rc = new RangeDecoder(chunk.data);
  const m = {
    polygonCount: new UnsignedModel(),
    vertexCount: new UnsignedModel(),
    label: array(8, () => new SymbolModel(3)),
    idDelta: new SignedModel(),
    normal: models(2), // 0: is z, 1: is y
    firstPosition: array(2, () => new SymbolModel(5)),
    firstA: new SignedModel(),
    same: models(36),
    position: array(6, () => new SymbolModel(5)),
    escape: array(2, () => new SignedModel()),
    daFromPrevious: new SignedModel(),
    daFromPlane: new SignedModel(),
  };
  const cornerOffset = (symbols, escape) => {
    const symbol = symbols.decode(rc);
    if (symbol !== ESCAPE) return symbol + SYMBOL_LOW;
    const offset = escape.decode(rc);
    if (offset === null) throw corrupt("a vertex is out of range");
    return offset;
  };
  const value = (model, what) => {
    const v = model.decode(rc);
    if (v === null) throw corrupt(what);
    return v;
  };

  const total = n * n * n;
  const named = decodeNamedCells(rc, n);

  const cells = [];
  const positions = [];
  const labels = [];
  const ids = [];
  const index = [];
  let previousLabel = 0;
  let previousId = 0;
  let polygons = 0;
  for (let i = 0; i < total; ++i) {
    if (!named[i]) continue;
    const key = cellAtMaskIndex(block, n, i);
    cells.push(key.join(","));
    const count = m.polygonCount.decode(rc);
    if (count === null || count > MAX_POLYGONS_PER_CELL) throw corrupt("a cell's polygon count is out of range");
    if (polygons + count > chunk.polygonCount) throw corrupt(`holds more than the ${chunk.polygonCount} polygons it declares`);
    const corner = key.map((k) => k * cellSteps);
    for (let p = 0; p < count; ++p) {
      const label = m.label[previousLabel].decode(rc);
      if (label >= LABEL_COUNT) throw corrupt(`label ${label} is unknown`);
      previousLabel = label;
      const id = previousId + value(m.idDelta, "a polygon id is out of range");
      if (id < 0 || id > 0xffffffff) throw corrupt("a polygon id is out of range");
      previousId = id;
      const vertexCount = value(m.vertexCount, "a polygon has too many vertices") + 1;
      if (vertexCount > MAX_VERTICES) throw corrupt(`polygon ${id} has too many vertices`);
      let a = 2;
      if (rc.bit(m.normal, 0) === 0) a = rc.bit(m.normal, 1) === 1 ? 1 : 0;
      const u = (a + 1) % 3;
      const v = (a + 2) % 3;
      const q = array(vertexCount, () => [0, 0, 0]);
      q[0][u] = corner[u] + cornerOffset(m.firstPosition[0], m.escape[0]);
      q[0][v] = corner[v] + cornerOffset(m.firstPosition[1], m.escape[1]);
      q[0][a] = corner[a] + value(m.firstA, "a vertex is out of range");
      for (let j = 1; j < vertexCount; ++j) {
        let uStayed = 0;
        for (let r = 0; r < 2; ++r) {
          const k = r === 0 ? u : v;
          const offset = q[j - 1][k] - corner[k];
          const where = offset <= 0 ? 0 : offset >= cellSteps ? 2 : 1;
          const context = ((r * 3 + where) * 2 + (r === 1 ? uStayed : 0)) * 3 + Math.min(j, 3) - 1;
          const same = rc.bit(m.same, context);
          q[j][k] = same ? q[j - 1][k] : corner[k] + cornerOffset(m.position[r * 3 + where], m.escape[r]);
          if (r === 0) uStayed = same;
        }
        const predicted = onPlane(q, j, u, v, a);
        const base = predicted ?? q[j - 1][a];
        q[j][a] = base + value(predicted === null ? m.daFromPrevious : m.daFromPlane, "a vertex is out of range");
      }
      const first = positions.length / 3;
      for (const point of q) {
        for (const c of point) if (c <= -MAX_LATTICE || c >= MAX_LATTICE) throw corrupt("a vertex is off the lattice");
        positions.push(point[0] * step, point[1] * step, point[2] * step);
        labels.push(label);
        ids.push(id);
      }
      for (let j = 1; j + 1 < vertexCount; ++j) index.push(first, first + j, first + j + 1);
      if (rc.overrun) throw corrupt("the code is truncated");
      ++polygons;
    }
  }
  if (rc.overrun) throw corrupt("the code is truncated");
  if (polygons !== chunk.polygonCount) throw corrupt(`declares ${chunk.polygonCount} polygons but holds ${polygons}`);
  return {
    mesh: true,
    positions: new Float32Array(positions),
    labels: new Uint8Array(labels),
    colors: null,
    polygonIds: new Uint32Array(ids),
    index: new Uint32Array(index),
    cells,
  };
}
