// Decodes a KIND_POINT_LATTICE chunk: the lattice point code of
// server/protocol/lattice_point_code.h, bit for bit. Returns the geometry the scene draws and
// the cells the chunk names:
// {mesh: false, positions, labels, colors, polygonIds: null, index: null, cells: ["x,y,z", ...]}.

import { LABEL_COUNT, MAX_LATTICE, RangeDecoder, SignedModel, SymbolModel, UnsignedModel, array, cellAtMaskIndex, decodeNamedCells, models } from "./range_decode.js";

const MAX_POINT_CELL_STEPS = 64;
const MAX_POINTS_PER_CELL = 2 ** 16;
const VOXEL_STEPS = 2;
const NO_NEIGHBOUR = 2;

function corrupt(what) {
  return new Error(`lattice point chunk: ${what}`);
}

// chunk: {block: {x, y, z}, blockCells, data: Uint8Array, quantisationM, cellSteps, pointCount}.
export function decodeLatticePoints(chunk) {
  const n = chunk.blockCells;
  const step = chunk.quantisationM;
  const cellSteps = chunk.cellSteps;
  if (n < 1 || n > 8) throw corrupt(`block_cells ${n} is outside [1, 8]`);
  if (!(step > 0)) throw corrupt("no positive quantisation step");
  if (cellSteps < 1 || cellSteps > MAX_POINT_CELL_STEPS) throw corrupt(`cell_steps ${cellSteps} is out of range`);
  const block = chunk.block ?? { x: 0, y: 0, z: 0 };
  const rc = new RangeDecoder(chunk.data);
  const named = decodeNamedCells(rc, n);
  const m = {
    pointCount: new UnsignedModel(),
    offGridCount: new UnsignedModel(),
    moreInVoxel: new UnsignedModel(),
    boxLow: array(3, () => new SymbolModel(6)),
    boxSize: array(3, () => new SymbolModel(6)),
    occupied: models(27),
    several: models(1),
    inVoxel: array(3, () => models(3)),
    color: array(3, () => new SignedModel()),
    label: array(8, () => new SymbolModel(3)),
    offGrid: array(3, () => new SignedModel()),
  };
  const edge = Math.floor(cellSteps / VOXEL_STEPS) + 1;
  const value = (model, what) => {
    const v = model.decode(rc);
    if (v === null) throw corrupt(what);
    return v;
  };
  // The previous point's colour and label (lattice_point_code.cpp Previous).
  let previousR = 128;
  let previousG = 128;
  let previousB = 128;
  let previousLabel = 0;
  const cells = [];
  const positions = [];
  const colors = [];
  const labels = [];
  // One point at lattice offset (ox, oy, oz) from its cell's corner, its colour predicted as
  // (pr, pg, pb) (lattice_point_code.cpp codeColorAndLabel).
  const point = (corner, ox, oy, oz, pr, pg, pb, what) => {
    const dg = value(m.color[0], what);
    const dr = value(m.color[1], what);
    const db = value(m.color[2], what);
    const r = pr + dr + dg;
    const g = pg + dg;
    const b = pb + db + dg;
    if (r < 0 || r > 255 || g < 0 || g > 255 || b < 0 || b > 255) throw corrupt(what);
    const label = m.label[previousLabel].decode(rc);
    if (label >= LABEL_COUNT) throw corrupt(what);
    previousR = r;
    previousG = g;
    previousB = b;
    previousLabel = label;
    const qx = corner[0] + ox;
    const qy = corner[1] + oy;
    const qz = corner[2] + oz;
    for (const q of [qx, qy, qz]) if (q <= -MAX_LATTICE || q >= MAX_LATTICE) throw corrupt("a point is off the lattice");
    positions.push(qx * step, qy * step, qz * step);
    colors.push(r, g, b);
    labels.push(label);
  };
  // Per voxel of the current cell's box: its point count, its first point's position bits and
  // colour; sized for the largest box once.
  const voxelCount = edge * edge * edge;
  const count = new Uint32Array(voxelCount);
  const bits = new Uint8Array(3 * voxelCount);
  const rgb = new Int16Array(3 * voxelCount);
  const before = [0, 0, 0];
  for (let i = 0; i < n * n * n; ++i) {
    if (!named[i]) continue;
    const key = cellAtMaskIndex(block, n, i);
    cells.push(key.join(","));
    const corner = key.map((k) => k * cellSteps);
    const total = m.pointCount.decode(rc);
    if (total === null || total > MAX_POINTS_PER_CELL || labels.length + total > chunk.pointCount) {
      throw corrupt(`holds more than the ${chunk.pointCount} points it declares`);
    }
    const offGridCount = m.offGridCount.decode(rc);
    if (offGridCount === null || offGridCount > total) throw corrupt("a cell's count of points off its grid is out of range");
    const gridCount = total - offGridCount;
    if (gridCount > 0) {
      const grid = "a cell's voxel grid is out of range";
      const low = [0, 0, 0];
      const size = [0, 0, 0];
      for (let k = 0; k < 3; ++k) {
        low[k] = m.boxLow[k].decode(rc);
        size[k] = m.boxSize[k].decode(rc) + 1;
        if (low[k] + size[k] > edge) throw corrupt(grid);
      }
      const [nx, ny, nz] = size;
      count.fill(0, 0, nx * ny * nz);
      let next = 0;
      for (let z = 0, v = 0; z < nz; ++z) {
        for (let y = 0; y < ny; ++y) {
          for (let x = 0; x < nx; ++x, ++v) {
            // The voxels before along x, y, z (-1: outside the box); context 9 z + 3 y + x.
            before[0] = x > 0 ? v - 1 : -1;
            before[1] = y > 0 ? v - nx : -1;
            before[2] = z > 0 ? v - nx * ny : -1;
            let context = 0;
            for (let k = 2; k >= 0; --k) context = 3 * context + (before[k] < 0 ? NO_NEIGHBOUR : count[before[k]] > 0 ? 1 : 0);
            if (rc.bit(m.occupied, context) === 0) continue;
            const inVoxel = rc.bit(m.several, 0) === 1 ? value(m.moreInVoxel, grid) + 2 : 1;
            if (next + inVoxel > gridCount) throw corrupt(grid);
            count[v] = inVoxel;
            let reference = -1;
            let neighbours = 0;
            let sumR = 0;
            let sumG = 0;
            let sumB = 0;
            for (const b of before) {
              if (b < 0 || count[b] === 0) continue;
              if (reference < 0) reference = b;
              sumR += rgb[3 * b];
              sumG += rgb[3 * b + 1];
              sumB += rgb[3 * b + 2];
              ++neighbours;
            }
            const half = Math.floor(neighbours / 2);
            for (let j = 0; j < inVoxel; ++j) {
              const bx = rc.bit(m.inVoxel[0], reference < 0 ? NO_NEIGHBOUR : bits[3 * reference]);
              const by = rc.bit(m.inVoxel[1], reference < 0 ? NO_NEIGHBOUR : bits[3 * reference + 1]);
              const bz = rc.bit(m.inVoxel[2], reference < 0 ? NO_NEIGHBOUR : bits[3 * reference + 2]);
              // The neighbours' mean, else (also for a voxel's later points) the previous point's.
              if (neighbours > 0) {
                point(corner, VOXEL_STEPS * (low[0] + x) + bx, VOXEL_STEPS * (low[1] + y) + by, VOXEL_STEPS * (low[2] + z) + bz,
                  Math.floor((sumR + half) / neighbours), Math.floor((sumG + half) / neighbours), Math.floor((sumB + half) / neighbours), grid);
              } else {
                point(corner, VOXEL_STEPS * (low[0] + x) + bx, VOXEL_STEPS * (low[1] + y) + by, VOXEL_STEPS * (low[2] + z) + bz,
                  previousR, previousG, previousB, grid);
              }
              if (j === 0) {
                bits.set([bx, by, bz], 3 * v);
                rgb.set([previousR, previousG, previousB], 3 * v);
              }
            }
            next += inVoxel;
          }
        }
      }
      if (next !== gridCount) throw corrupt(grid);
    }
    for (let j = 0; j < offGridCount; ++j) {
      const what = "a point off its cell's grid is out of range";
      const ox = value(m.offGrid[0], what);
      const oy = value(m.offGrid[1], what);
      const oz = value(m.offGrid[2], what);
      point(corner, ox, oy, oz, previousR, previousG, previousB, what);
    }
    if (rc.overrun) throw corrupt("the code is truncated");
  }
  if (rc.overrun) throw corrupt("the code is truncated");
  if (labels.length !== chunk.pointCount) throw corrupt(`declares ${chunk.pointCount} points but holds ${labels.length}`);
  return {
    mesh: false,
    positions: new Float32Array(positions),
    labels: new Uint8Array(labels),
    colors: new Uint8Array(colors),
    polygonIds: null,
    index: null,
    cells,
  };
}
