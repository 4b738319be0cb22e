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
const RUNS = 16;
const RUN_SLACK = 8; // the encoder's; the decoder takes any slack

function corrupt(what) {
  return new Error(`lattice polygon chunk: ${what}`);
}

function floorDiv(a, b) {
  return Math.floor(a / b); // exact: |a| < 2^40, b > 0
}

const within = (d) => d >= -PLANE_SPAN && d <= PLANE_SPAN;

// Twice the area of triangle (0, j, k) projected along a; 0 beyond PLANE_SPAN
// (lattice_polygon_code.cpp fanArea).
function fanArea(q, j, k, u, v) {
  const u1 = q[j][u] - q[0][u];
  const v1 = q[j][v] - q[0][v];
  const u2 = q[k][u] - q[0][u];
  const v2 = q[k][v] - q[0][v];
  if (!within(u1) || !within(v1) || !within(u2) || !within(v2)) return 0;
  return Math.abs(u1 * v2 - v1 * u2);
}

// Where vertex i meets the plane of vertices 0, j and k along axis a (lattice_polygon_code.cpp
// onPlane).
function onPlane(q, j, k, i, u, v, a) {
  const d1 = [0, 0, 0];
  const d2 = [0, 0, 0];
  for (let c = 0; c < 3; ++c) {
    d1[c] = q[j][c] - q[0][c];
    d2[c] = q[k][c] - q[0][c];
    if (!within(d1[c]) || !within(d2[c])) return null;
  }
  const du = q[i][u] - q[0][u];
  const dv = q[i][v] - q[0][v];
  if (!within(du) || !within(dv)) return null;
  const normal = (c) => d1[(c + 1) % 3] * d2[(c + 2) % 3] - d1[(c + 2) % 3] * d2[(c + 1) % 3];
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

// Mask indices of an n^3 block in Z-order of their cells, x lowest (lattice_cells.cpp zOrder).
function zOrder(n) {
  const code = (i) => {
    const c = [i % n, Math.floor(i / n) % n, Math.floor(i / (n * n))];
    let z = 0;
    for (let b = 0; b < 4; ++b) for (let k = 0; k < 3; ++k) z += ((c[k] >> b) & 1) * 2 ** (3 * b + k);
    return z;
  };
  return Array.from({ length: n * n * n }, (_, i) => i).sort((a, b) => code(a) - code(b));
}

// Ids as continuations of the most recent runs, else jumps from the previous id
// (lattice_polygon_code.cpp IdRuns).
class IdRuns {
  constructor() {
    this.next = []; // the runs' next ids, the most recent first
    this.previous = 0;
  }
  decode(rc, m) {
    let id;
    if (rc.bit(m.idContinues, 0) === 1) {
      const run = m.idRun.decode(rc);
      if (run >= this.next.length) return null;
      const slack = m.idSlack.decode(rc);
      if (slack === null) return null;
      id = this.next[run] + slack;
      this.next.splice(run, 1);
    } else {
      const jump = m.idJump.decode(rc);
      if (jump === null) return null;
      id = this.previous + jump;
    }
    if (id < 0 || id > 0xffffffff) return null;
    this.previous = id;
    this.next.unshift(id + 1);
    if (this.next.length > RUNS) this.next.pop();
    return id;
  }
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
    idContinues: models(1),
    idRun: new SymbolModel(4),
    idSlack: new SignedModel(),
    idJump: new SignedModel(),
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
  for (let i = 0; i < total; ++i) if (named[i]) cells.push(cellAtMaskIndex(block, n, i).join(","));
  const positions = [];
  const labels = [];
  const ids = [];
  const index = [];
  let previousLabel = 0;
  const idRuns = new IdRuns();
  let polygons = 0;
  for (const i of zOrder(n)) {
    if (!named[i]) continue;
    const key = cellAtMaskIndex(block, n, i);
    const count = m.polygonCount.decode(rc);
    if (count === null || count > MAX_POLYGONS_PER_CELL) throw corrupt("a cell's polygon count is out of range");
    if (polygons + count > chunk.polygonCount) throw corrupt(`holds more than the ${chunk.polygonCount} polygons it declares`);
    const corner = key.map((k) => k * cellSteps);
    for (let p = 0; p < count; ++p) {
      const label = m.label[previousLabel].decode(rc);
      if (label >= LABEL_COUNT) throw corrupt(`label ${label} is unknown`);
      previousLabel = label;
      const id = idRuns.decode(rc, m);
      if (id === null) throw corrupt("a polygon id is out of range");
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
      let fan = [0, 0];
      let fanWidth = 0;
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
        const predicted = fanWidth > 0 ? onPlane(q, fan[0], fan[1], j, u, v, a) : null;
        const base = predicted ?? q[j - 1][a];
        q[j][a] = base + value(predicted === null ? m.daFromPrevious : m.daFromPlane, "a vertex is out of range");
        for (let k = 1; k < j; ++k) {
          const area = fanArea(q, k, j, u, v);
          if (area > fanWidth) {
            fanWidth = area;
            fan = [k, j];
          }
        }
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
