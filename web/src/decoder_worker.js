// Web Worker: Draco decoding off the main thread, so rendering never waits for geometry.
// Loads three.js' Draco decoder (copied to draco/ next to the page at build time).
import { decodeDraco } from "./draco_decode.js";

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
  const { id, bytes } = event.data;
  try {
    const draco = await decoderModule();
    const g = decodeDraco(draco, new Int8Array(bytes));
    const transfer = [g.positions.buffer, g.labels.buffer];
    if (g.colors) transfer.push(g.colors.buffer);
    if (g.index) transfer.push(g.index.buffer, g.polygonIds.buffer);
    self.postMessage({ id, geometry: g }, transfer);
  } catch (error) {
    self.postMessage({ id, error: String(error.message ?? error) });
  }
};
