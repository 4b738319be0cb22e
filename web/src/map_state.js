// The browser's copy of the server's map: MapDelta messages applied in order, with the rule
// of protocol::MapReplica (server/protocol/map_replica.h): each chunk replaces everything held
// for the cells it names, removed cells lose their content; a delta that does not follow the
// version held is refused. Chunks are decoded (off the main thread) by the injected
// `decode(chunk)`, which resolves to the chunk's geometry (with `cells` for lattice chunks,
// which name their cells inside the code); deltas are applied one at a time,
// in arrival order, however long their decoding takes.
import { chunkCells } from "./protocol.js";

export class MapState {
  // decode(chunk) -> Promise<geometry>; onChange({added, removed}) after every delta.
  constructor(decode, onChange = () => {}) {
    this.decode = decode;
    this.onChange = onChange;
    this.chunks = new Map(); // id -> {cells, kind, geometry, polygons, points}
    this.chunkOfCell = new Map(); // "x,y,z" -> id
    this.nextId = 1;
    this.version = 0n;
    this.complete = true;
    this.pending = Promise.resolve();
  }

  // Queues `delta`; resolves once it is applied (or rejects with the reason it was refused).
  apply(delta) {
    const applied = this.pending.then(() => this.applyNow(delta));
    this.pending = applied.catch(() => {});
    return applied;
  }

  async applyNow(delta) {
    const from = BigInt(delta.fromVersion);
    if (!delta.fullSnapshot && from !== this.version) {
      throw new Error(`map delta from version ${from} does not follow version ${this.version}`);
    }
    const decoded = await Promise.all(
      delta.chunks.map(async (chunk) => {
        const geometry = chunk.data.length > 0 ? await this.decode(chunk) : null;
        return {
          cells: geometry?.cells ?? chunkCells(chunk),
          kind: chunk.kind,
          polygons: chunk.polygonCount,
          points: chunk.pointCount,
          geometry,
        };
      }),
    );
    const removed = [];
    if (delta.fullSnapshot) {
      for (const [id, chunk] of this.chunks) removed.push({ id, chunk });
      this.chunks.clear();
      this.chunkOfCell.clear();
    }
    const drop = (cell) => {
      const id = this.chunkOfCell.get(cell);
      if (id === undefined) return;
      const chunk = this.chunks.get(id);
      for (const c of chunk.cells) this.chunkOfCell.delete(c);
      this.chunks.delete(id);
      removed.push({ id, chunk });
    };
    for (const chunk of decoded) chunk.cells.forEach(drop);
    for (const cell of delta.removedCells) drop(`${cell.x},${cell.y},${cell.z}`);
    const added = [];
    for (const chunk of decoded) {
      const id = this.nextId++;
      for (const cell of chunk.cells) this.chunkOfCell.set(cell, id);
      this.chunks.set(id, chunk);
      added.push({ id, chunk });
    }
    this.complete = !delta.moreFollows;
    this.version = this.complete ? BigInt(delta.toVersion) : from;
    this.onChange({ added, removed });
  }

  get cellCount() {
    return this.chunkOfCell.size;
  }

  get polygonCount() {
    let n = 0;
    for (const chunk of this.chunks.values()) n += chunk.polygons;
    return n;
  }

  get pointCount() {
    let n = 0;
    for (const chunk of this.chunks.values()) n += chunk.points;
    return n;
  }

  // Forget everything (a new view mode).
  clear() {
    const removed = [...this.chunks].map(([id, chunk]) => ({ id, chunk }));
    this.chunks.clear();
    this.chunkOfCell.clear();
    this.version = 0n;
    this.complete = true;
    this.onChange({ added: [], removed });
  }
}
