// Uses the installed client library the way a script would: parses a server URL, encodes
// and decodes a geometry chunk, and reports a clear error when no server listens.
#include <cstdio>

#include "flatland/client/client.h"
#include "protocol/geometry_codec.h"

int main() {
  using namespace flatland;
  const auto url = client::parseUrl("ws://127.0.0.1:9/ws");
  if (!url.ok() || url->port != "9") return 1;
  protocol::CellContent cell;
  cell.polygons.push_back({7, Label::kGround, {{0, 0, 0}, {0.1f, 0, 0}, {0, 0.1f, 0}}});
  const auto chunk = protocol::encodePolygonChunk({0, 0, 0}, 4, {&cell, 1}, {});
  if (!chunk.ok()) return 2;
  const auto decoded = protocol::decodeChunk(*chunk);
  if (!decoded.ok() || decoded->polygons.size() != 1 || decoded->polygons[0].id != 7) return 3;
  const auto connected =
      client::Client::connect({"ws://127.0.0.1:9/ws", "", std::chrono::seconds(2), ""});
  if (connected.ok() || connected.status().code() != StatusCode::kUnavailable) return 4;
  std::printf("consumer ok: %s\n", connected.status().message().c_str());
  return 0;
}
