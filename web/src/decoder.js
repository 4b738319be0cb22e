// The main thread's side of the decoding worker: decode(chunk) -> Promise<geometry>.
export function createDecoder() {
  const worker = new Worker(new URL("./decoder_worker.js", import.meta.url));
  const waiting = new Map();
  let next = 1;
  worker.onmessage = ({ data }) => {
    const job = waiting.get(data.id);
    waiting.delete(data.id);
    if (data.error) job.reject(new Error(data.error));
    else job.resolve(data.geometry);
  };
  return (chunk) =>
    new Promise((resolve, reject) => {
      const id = next++;
      waiting.set(id, { resolve, reject });
      const data = chunk.data.slice();
      const { kind, block, blockCells, quantisationM, cellSteps, polygonCount, pointCount } = chunk;
      const job = { kind, block: block && { x: block.x, y: block.y, z: block.z }, blockCells, data, quantisationM, cellSteps, polygonCount, pointCount };
      worker.postMessage({ id, chunk: job }, [data.buffer]);
    });
}
