// Web Worker: geometry decoding off the main thread, so rendering never waits for it. Lattice
// polygon and point chunks decode in plain JavaScript; Draco chunks with three.js' Draco decoder (copied
// to draco/ next to the page at build time), loaded on the first one.
import { GeometryChunk_Kind } from "./gen/flatland/v1/flatland_pb.js";
import { decodeDraco } from "./draco_decode.js";
import { decodeLattice } from "./lattice_decode.js";
import { decodeLatticePoints } from "./lattice_point_decode.js";

const base = new URL("../draco/", self.location.href);
let ready = null;

function decoderModule() {
  if (!ready) {
    ready = (async () => {
      importScripts(new URL("draco_wasm_wrapper.js", base).href);
      const wasm = await (await fetch(new URL("draco_decoder.wasm", base))).arrayBuffer();
      return new Promise((resolve) => {
        // eslint-disable-next-line no-undef
        DracoDecoderModule({ wasmBinary: wasm, onModuleLoaded: (draco) => resolve(draco) });
      });
    })();
  }
  return ready;
}

self.onmessage = async (event) => {
  const { id, chunk } = event.data;
  try {
    const g =
      chunk.kind === GeometryChunk_Kind.POLYGON_LATTICE
        ? decodeLattice(chunk)
        : chunk.kind === GeometryChunk_Kind.POINT_LATTICE
          ? decodeLatticePoints(chunk)
          : decodeDraco(await decoderModule(), new Int8Array(chunk.data.buffer));
    const transfer = [g.positions.buffer, g.labels.buffer];
    if (g.colors) transfer.push(g.colors.buffer);
    if (g.index) transfer.push(g.index.buffer, g.polygonIds.buffer);
    self.postMessage({ id, geometry: g }, transfer);
  } catch (error) {
    self.postMessage({ id, error: String(error.message ?? error) });
  }
};
