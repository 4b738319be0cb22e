// Rendering benchmark (bench.html): frame time of the map view with 200k polygons and 1M
// points, as the UI holds them (one mesh or point cloud per streamed chunk), against the
// same geometry merged into one mesh and one point cloud (the fewest draw calls).
// The result lands in window.benchResult.
import { MapView } from "./scene.js";

const POLYGONS = 200_000, POINTS = 1_000_000;
// Small chunks, the worst case for per-object cost: 4x4x4-cell blocks of a mapped room (the
// default 8x8x8 blocks hold about 8 times as much, so a map is fewer, larger objects).
const POLYGONS_PER_CHUNK = 40, POINTS_PER_CHUNK = 800;

// Unit quads on a wavy 0.1 m grid (two triangles each), labels cycling.
function polygonChunk(first, count) {
  const positions = new Float32Array(count * 4 * 3);
  const labels = new Uint8Array(count * 4);
  const index = new Uint32Array(count * 6);
  const side = Math.ceil(Math.sqrt(POLYGONS));
  for (let k = 0; k < count; ++k) {
    const p = first + k;
    const x = (p % side) * 0.1 - side * 0.05, y = Math.floor(p / side) * 0.1 - side * 0.05;
    const z = 0.3 * Math.sin(x * 0.7) * Math.cos(y * 0.5);
    const corners = [[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]];
    corners.forEach(([dx, dy], c) => positions.set([x + dx, y + dy, z], (4 * k + c) * 3));
    labels.fill(1 + (p % 5), 4 * k, 4 * k + 4);
    index.set([4 * k, 4 * k + 1, 4 * k + 2, 4 * k, 4 * k + 2, 4 * k + 3], 6 * k);
  }
  return { mesh: true, positions, labels, colors: null, index };
}

function pointChunk(first, count) {
  const positions = new Float32Array(count * 3);
  const colors = new Uint8Array(count * 3);
  const labels = new Uint8Array(count);
  for (let k = 0; k < count; ++k) {
    const p = first + k;
    const a = p * 0.001;
    positions.set([Math.cos(a) * (3 + (p % 100) * 0.02), Math.sin(a) * (3 + (p % 100) * 0.02), (p % 97) * 0.02], 3 * k);
    colors.set([(p * 7) % 255, (p * 13) % 255, (p * 29) % 255], 3 * k);
    labels[k] = 3;
  }
  return { mesh: false, positions, labels, colors, index: null };
}

function frameTimes(view, frames) {
  return new Promise((resolve) => {
    const times = [];
    let last = performance.now();
    const step = () => {
      view.render();
      const now = performance.now();
      times.push(now - last);
      last = now;
      if (times.length < frames) requestAnimationFrame(step);
      else resolve(times.slice(5).sort((a, b) => a - b)); // the first frames compile shaders
    };
    requestAnimationFrame(step);
  });
}

async function measure(polygonsPerChunk, pointsPerChunk) {
  const view = new MapView(document.getElementById("view"));
  view.camera.position.set(-25, -25, 20);
  view.controls.target.set(0, 0, 0);
  let id = 1;
  for (let p = 0; p < POLYGONS; p += polygonsPerChunk) view.addChunk(id++, polygonChunk(p, Math.min(polygonsPerChunk, POLYGONS - p)));
  for (let p = 0; p < POINTS; p += pointsPerChunk) view.addChunk(id++, pointChunk(p, Math.min(pointsPerChunk, POINTS - p)));
  const times = await frameTimes(view, 40);
  for (let k = 1; k < id; ++k) view.removeChunk(k);
  view.renderer.dispose();
  return { median_ms: times[times.length >> 1], p95_ms: times[Math.floor(times.length * 0.95)], draw_objects: id - 1 };
}

window.benchResult = (async () => ({
  polygons: POLYGONS,
  points: POINTS,
  chunked: await measure(POLYGONS_PER_CHUNK, POINTS_PER_CHUNK),
  merged: await measure(POLYGONS, POINTS),
}))();
