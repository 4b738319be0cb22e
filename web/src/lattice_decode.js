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

// Where the plane through p0, p1 and p2 meets the line (pu, pv) along axis a
// (lattice_polygon_code.cpp heightOn).
function heightOn(p0, p1, p2, pu, pv, u, v, a) {
  const d1 = [0, 0, 0];
  const d2 = [0, 0, 0];
  for (let c = 0; c < 3; ++c) {
    d1[c] = p1[c] - p0[c];
    d2[c] = p2[c] - p0[c];
    if (!within(d1[c]) || !within(d2[c])) return null;
  }
  const du = pu - p0[u];
  const dv = pv - p0[v];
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
  return p0[a] + offset;
}

// The planes (widest triangles) and labels of the polygons coded so far, by cell-mask index; a
// polygon's reference is the first of its axis in the cell before it along x, y, then z
// (lattice_polygon_code.cpp CodedPlanes).
class CodedPlanes {
  constructor(n) {
    this.n = n;
    this.byCell = Array.from({ length: n * n * n }, () => []);
  }
  reference(i, axis) {
    const n = this.n;
    const before = [
      [i % n > 0, 1],
      [Math.floor(i / n) % n > 0, n],
      [Math.floor(i / (n * n)) > 0, n * n],
    ];
    for (const [has, step] of before) {
      if (!has) continue;
      for (const c of this.byCell[i - step]) if (c.axis === axis) return c;
    }
    return null;
  }
  add(i, plane) {
    this.byCell[i].push(plane);
  }
}

// Mask indices of an n^3 block in Z-order of their cells, x lowest (lattice_cells.cpp zOrder),
// computed once per block size.
const zOrders = new Map();
function zOrder(n) {
  if (!zOrders.has(n)) {
    const code = (i) => {
      const c = [i % n, Math.floor(i / n) % n, Math.floor(i / (n * n))];
      let z = 0;
      for (let b = 0; b < 4; ++b) for (let k = 0; k < 3; ++k) z += ((c[k] >> b) & 1) * 2 ** (3 * b + k);
      return z;
    };
    zOrders.set(n, Array.from({ length: n * n * n }, (_, i) => i).sort((a, b) => code(a) - code(b)));
  }
  return zOrders.get(n);
}

// Ids as continuations of the most recent runs, else whole in the chunk's id width
// (lattice_polygon_code.cpp IdRuns).
class IdRuns {
  constructor(width) {
    this.width = width;
    this.next = []; // the runs' next ids, the most recent first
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
      id = 0;
      for (let b = this.width - 1; b >= 0; --b) id += rc.bit(m.idStart, b) * 2 ** b;
    }
    if (id < 0 || id > 0xffffffff) return null;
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
    label: array(16, () => new SymbolModel(3)), // by (a is z, the reference's or previous label)
    idWidth: new UnsignedModel(),
    idContinues: models(1),
    idRun: new SymbolModel(4),
    idSlack: new SignedModel(),
    idStart: models(32),
    normal: models(2), // 0: is z, 1: is y
    firstPosition: array(2, () => new SymbolModel(5)),
    firstA: new SymbolModel(5),
    firstAEscape: new SignedModel(),
    firstAFromReference: new SignedModel(),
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
  const idWidth = m.idWidth.decode(rc);
  if (idWidth === null || idWidth > 32) throw corrupt("the id width is out of range");
  const idRuns = new IdRuns(idWidth);
  const planes = new CodedPlanes(n);
  let polygons = 0;
  for (const i of zOrder(n)) {
    if (!named[i]) continue;
    const key = cellAtMaskIndex(block, n, i);
    const count = m.polygonCount.decode(rc);
    if (count === null || count > MAX_POLYGONS_PER_CELL) throw corrupt("a cell's polygon count is out of range");
    if (polygons + count > chunk.polygonCount) throw corrupt(`holds more than the ${chunk.polygonCount} polygons it declares`);
    const corner = key.map((k) => k * cellSteps);
    for (let p = 0; p < count; ++p) {
      let a = 2;
      if (rc.bit(m.normal, 0) === 0) a = rc.bit(m.normal, 1) === 1 ? 1 : 0;
      const u = (a + 1) % 3;
      const v = (a + 2) % 3;
      const reference = planes.reference(i, a);
      const label = m.label[(a === 2 ? 8 : 0) + (reference ? reference.label : previousLabel)].decode(rc);
      if (label >= LABEL_COUNT) throw corrupt(`label ${label} is unknown`);
      previousLabel = label;
      const id = idRuns.decode(rc, m);
      if (id === null) throw corrupt("a polygon id is out of range");
      const vertexCount = value(m.vertexCount, "a polygon has too many vertices") + 1;
      if (vertexCount > MAX_VERTICES) throw corrupt(`polygon ${id} has too many vertices`);
      const q = array(vertexCount, () => [0, 0, 0]);
      q[0][u] = corner[u] + cornerOffset(m.firstPosition[0], m.escape[0]);
      q[0][v] = corner[v] + cornerOffset(m.firstPosition[1], m.escape[1]);
      const onReference = reference
        ? heightOn(reference.points[0], reference.points[1], reference.points[2], q[0][u], q[0][v], u, v, a)
        : null;
      q[0][a] =
        onReference === null
          ? corner[a] + cornerOffset(m.firstA, m.firstAEscape)
          : onReference + value(m.firstAFromReference, "a vertex is out of range");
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
        const predicted = fanWidth > 0 ? heightOn(q[0], q[fan[0]], q[fan[1]], q[j][u], q[j][v], u, v, a) : null;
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
      if (fanWidth > 0) planes.add(i, { axis: a, label, points: [q[0], q[fan[0]], q[fan[1]]] });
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
