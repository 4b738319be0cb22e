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
  let previous = { rgb: [128, 128, 128], label: 0 };
  // Colour and label of one point (lattice_point_code.cpp codeColorAndLabel).
  const colorAndLabel = (predicted, what) => {
    const dg = value(m.color[0], what);
    const dr = value(m.color[1], what);
    const db = value(m.color[2], what);
    const rgb = [predicted[0] + dr + dg, predicted[1] + dg, predicted[2] + db + dg];
    if (rgb.some((c) => c < 0 || c > 255)) throw corrupt(what);
    const label = m.label[previous.label].decode(rc);
    if (label >= LABEL_COUNT) throw corrupt(what);
    previous = { rgb, label };
    return previous;
  };

  const cells = [];
  const positions = [];
  const colors = [];
  const labels = [];
  const emit = (corner, offset, point) => {
    for (let k = 0; k < 3; ++k) {
      const q = corner[k] + offset[k];
      if (q <= -MAX_LATTICE || q >= MAX_LATTICE) throw corrupt("a point is off the lattice");
      positions.push(q * step);
    }
    colors.push(...point.rgb);
    labels.push(point.label);
  };
  for (let i = 0; i < n * n * n; ++i) {
    if (!named[i]) continue;
    const key = cellAtMaskIndex(block, n, i);
    cells.push(key.join(","));
    const corner = key.map((k) => k * cellSteps);
    const count = m.pointCount.decode(rc);
    if (count === null || count > MAX_POINTS_PER_CELL || labels.length + count > chunk.pointCount) {
      throw corrupt(`holds more than the ${chunk.pointCount} points it declares`);
    }
    const offGridCount = m.offGridCount.decode(rc);
    if (offGridCount === null || offGridCount > count) throw corrupt("a cell's count of points off its grid is out of range");
    const gridCount = count - offGridCount;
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
      const voxels = array(nx * ny * nz, () => ({ count: 0, inVoxel: [0, 0, 0], rgb: null }));
      let next = 0;
      for (let z = 0, v = 0; z < nz; ++z) {
        for (let y = 0; y < ny; ++y) {
          for (let x = 0; x < nx; ++x, ++v) {
            const before = [x > 0 ? voxels[v - 1] : null, y > 0 ? voxels[v - nx] : null, z > 0 ? voxels[v - nx * ny] : null];
            let context = 0;
            for (let k = 2; k >= 0; --k) context = 3 * context + (before[k] ? (before[k].count > 0 ? 1 : 0) : NO_NEIGHBOUR);
            if (rc.bit(m.occupied, context) === 0) continue;
            const voxel = voxels[v];
            const inVoxel = rc.bit(m.several, 0) === 1 ? value(m.moreInVoxel, grid) + 2 : 1;
            if (next + inVoxel > gridCount) throw corrupt(grid);
            voxel.count = inVoxel;
            const occupiedBefore = before.filter((b) => b && b.count > 0);
            const reference = occupiedBefore[0] ?? null;
            // The neighbours' mean, else (also for a voxel's later points) the previous point's.
            const mean = (k) => {
              const sum = occupiedBefore.reduce((s, b) => s + b.rgb[k], 0);
              return Math.floor((sum + Math.floor(occupiedBefore.length / 2)) / occupiedBefore.length);
            };
            const cornerSteps = [VOXEL_STEPS * (low[0] + x), VOXEL_STEPS * (low[1] + y), VOXEL_STEPS * (low[2] + z)];
            for (let j = 0; j < inVoxel; ++j) {
              const offset = [0, 0, 0];
              for (let k = 0; k < 3; ++k) {
                const bit = rc.bit(m.inVoxel[k], reference ? reference.inVoxel[k] : NO_NEIGHBOUR);
                offset[k] = cornerSteps[k] + bit;
                if (j === 0) voxel.inVoxel[k] = bit;
              }
              const predicted = [0, 1, 2].map((k) => (occupiedBefore.length > 0 ? mean(k) : previous.rgb[k]));
              const point = colorAndLabel(predicted, grid);
              if (j === 0) voxel.rgb = point.rgb;
              emit(corner, offset, point);
            }
            next += inVoxel;
          }
        }
      }
      if (next !== gridCount) throw corrupt(grid);
    }
    for (let j = 0; j < offGridCount; ++j) {
      const what = "a point off its cell's grid is out of range";
      const offset = [0, 1, 2].map((k) => value(m.offGrid[k], what));
      emit(corner, offset, colorAndLabel(previous.rgb, what));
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
