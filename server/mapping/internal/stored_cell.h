// The stored form of map cells, shared by .flmap files and the map journal: protobuf
// StoredCell encoding and decoding, CRC-32 and little-endian integers.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "core/status.h"
#include "flatland/v1/map_file.pb.h"
#include "mapping/polygon_map.h"

namespace flatland::mapping::internal {

uint32_t crc32(std::string_view bytes);

template <typename T>
void appendLittleEndian(std::string& out, T value) {
  for (size_t i = 0; i < sizeof(T); ++i)
    out.push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}

template <typename T>
T readLittleEndian(const char* p) {
  T value = 0;
  for (size_t i = 0; i < sizeof(T); ++i)
    value |= static_cast<T>(static_cast<uint8_t>(p[i])) << (8 * i);
  return value;
}

void encodeCell(const CellKey& key, const MapCell& cell, v1::StoredCell& stored);
inline CellKey keyOf(const v1::StoredCell& c) { return CellKey{c.x(), c.y(), c.z()}; }
// DataLoss naming `path` and the cell or polygon when the stored cell is malformed.
StatusOr<MapCell> decodeCell(const v1::StoredCell& c, const std::string& path);

// The bytes of a .flmap file holding `file` (map_file.cpp: magic, format version, length,
// body, CRC-32).
std::string mapFileBytes(const v1::MapFile& file);

}  // namespace flatland::mapping::internal
