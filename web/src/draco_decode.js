// Decodes one flatland.v1.GeometryChunk's Draco bytes with a Draco decoder module (the
// browser's from three.js' draco_wasm_wrapper, or npm draco3d's in Node). Attribute unique
// ids as the server writes them (server/protocol/geometry_codec.h): mesh 0 position, 1 label,
// 2 polygon id; point cloud 0 position, 1 colour, 2 label.
// Returns {mesh: bool, positions: Float32Array, labels: Uint8Array, colors: Uint8Array | null,
// polygonIds: Uint32Array | null, index: Uint32Array | null}.
export function decodeDraco(draco, bytes) {
  const decoder = new draco.Decoder();
  const type = decoder.GetEncodedGeometryType(bytes);
  const mesh = type === draco.TRIANGULAR_MESH;
  if (!mesh && type !== draco.POINT_CLOUD) {
    draco.destroy(decoder);
    throw new Error("geometry chunk: not a Draco mesh or point cloud");
  }
  const geometry = mesh ? new draco.Mesh() : new draco.PointCloud();
  try {
    const status = mesh
      ? decoder.DecodeArrayToMesh(bytes, bytes.byteLength, geometry)
      : decoder.DecodeArrayToPointCloud(bytes, bytes.byteLength, geometry);
    if (!status.ok() || geometry.ptr === 0) {
      throw new Error(`geometry chunk: Draco: ${status.error_msg()}`);
    }
    const read = (uniqueId, TypedArray, dataType) => {
      const attribute = decoder.GetAttributeByUniqueId(geometry, uniqueId);
      if (!attribute || attribute.ptr === 0) throw new Error(`geometry chunk lacks attribute ${uniqueId}`);
      const count = geometry.num_points() * attribute.num_components();
      const bytesLength = count * TypedArray.BYTES_PER_ELEMENT;
      const ptr = draco._malloc(bytesLength);
      decoder.GetAttributeDataArrayForAllPoints(geometry, attribute, dataType, bytesLength, ptr);
      const out = new TypedArray(draco.HEAPF32.buffer, ptr, count).slice();
      draco._free(ptr);
      return out;
    };
    const positions = read(0, Float32Array, draco.DT_FLOAT32);
    if (mesh) {
      const labels = read(1, Uint8Array, draco.DT_UINT8);
      const polygonIds = read(2, Uint32Array, draco.DT_UINT32);
      const indexCount = geometry.num_faces() * 3;
      const ptr = draco._malloc(indexCount * 4);
      decoder.GetTrianglesUInt32Array(geometry, indexCount * 4, ptr);
      const index = new Uint32Array(draco.HEAPF32.buffer, ptr, indexCount).slice();
      draco._free(ptr);
      return { mesh, positions, labels, colors: null, polygonIds, index };
    }
    const colors = read(1, Uint8Array, draco.DT_UINT8);
    const labels = read(2, Uint8Array, draco.DT_UINT8);
    return { mesh, positions, labels, colors, polygonIds: null, index: null };
  } finally {
    draco.destroy(geometry);
    draco.destroy(decoder);
  }
}
