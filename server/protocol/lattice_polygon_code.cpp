#include "protocol/lattice_polygon_code.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <bit>
#include <cstdlib>
#include <optional>

#include "protocol/lattice_cells.h"
#include "protocol/lattice_chunk_reader.h"

namespace flatland::protocol {
namespace {

constexpr uint32_t kMaxPolygonsPerCell = 64;
constexpr uint32_t kMaxVertices = 256;  // convex hulls in a cell have a few dozen at most
// Lattice steps within which the plane prediction is used: its products stay below 2^40, exact
// in the browser's doubles as in int64.
constexpr int64_t kPlaneSpan = 4096;
// Positions along u and v relative to the cell corner as 5-bit symbols: offset + 4, 31 = escape.
constexpr int64_t kSymbolLow = -4;
constexpr uint32_t kEscape = 31;

static_assert(kLabelCount <= 8, "labels are coded as 3-bit symbols");

// The axis closest to the polygon's normal (a) and the two in-plane axes after it, cyclically.
struct Axes {
  int u, v, a;
};
Axes axesAround(int a) { return {(a + 1) % 3, (a + 2) % 3, a}; }

// Ids as continuations of runs. The map numbers the polygons a keyframe adds in Z-order of
// their cells and the code visits a block's cells in Z-order, so most ids continue one of the
// kRuns most recent runs (one more than an id coded a few polygons before, give or take
// kRunSlack for polygons merged away in between): the run and the slack. An id that starts a
// run is coded whole, in as many bits as the chunk's largest id needs (a model for each).
constexpr uint32_t kRuns = 16;
constexpr int64_t kRunSlack = 8;
constexpr uint32_t kIdBits = 32;

struct IdModels {
  UnsignedModel width;
  BitModel continues;
  SymbolModel<4> run;
  SignedModel slack;
  std::array<BitModel, kIdBits> start{};  // by bit
};

class IdRuns {
 public:
  // The chunk's id width from its largest id (the encoder's). False for a width out of range.
  template <typename IO>
  bool codeWidth(IO& io, IdModels& m, uint32_t largest_id) {
    width_ = static_cast<uint32_t>(std::bit_width(largest_id));
    return io.value(m.width, width_) && width_ <= kIdBits;
  }
  // `id` is the encoder's (the decoder's is filled in). False for an id out of range.
  template <typename IO>
  bool code(IO& io, IdModels& m, int64_t& id) {
    uint32_t run = kRuns;
    for (uint32_t j = 0; j < next_.size(); ++j) {
      const int64_t off = std::abs(id - next_[j]);
      if (off <= kRunSlack && (run == kRuns || off < std::abs(id - next_[run]))) run = j;
    }
    int continues = run < kRuns;
    io.bit(m.continues, continues);
    if (continues) {
      if (!io.symbol(m.run, run) || run >= next_.size()) return false;
      int64_t slack = id - next_[run];
      if (!io.value(m.slack, slack)) return false;
      id = next_[run] + slack;
      next_.erase(next_.begin() + run);
    } else {
      int64_t start = 0;
      for (uint32_t b = width_; b-- > 0;) {
        int bit = static_cast<int>((id >> b) & 1);
        io.bit(m.start[b], bit);
        start |= int64_t{bit} << b;
      }
      id = start;
    }
    if (id < 0 || id > 0xFFFFFFFFll) return false;
    next_.insert(next_.begin(), id + 1);
    if (next_.size() > kRuns) next_.pop_back();
    return true;
  }

 private:
  uint32_t width_ = 0;
  std::vector<int64_t> next_;  // the runs' next ids, the most recent first
};

struct Models {
  NamedCellModels named_cell{};
  UnsignedModel polygon_count, vertex_count;
  std::array<SymbolModel<3>, 2 * 8> label{};  // by labelContext()
  IdModels id;
  BitModel normal_is_z, normal_is_y;
  std::array<SymbolModel<5>, 2> first_position{};  // u, v of the first vertex
  SymbolModel<5> first_a{};                        // as first_position, with its own escape
  SignedModel first_a_escape, first_a_from_reference;
  // Later vertices, u then v: "as before", by (axis, where the previous vertex lies: below,
  // inside or above the cell, whether u stayed (for v), vertex 1, 2 or later).
  std::array<BitModel, 2 * 3 * 2 * 3> same{};
  std::array<SymbolModel<5>, 2 * 3> position{};  // by (axis, where the previous vertex lies)
  std::array<SignedModel, 2> escape;             // by axis
  SignedModel da_from_previous, da_from_plane;
};

bool withinSpan(int64_t d) { return d >= -kPlaneSpan && d <= kPlaneSpan; }

// Twice the area of triangle (0, j, k) projected along a; 0 beyond kPlaneSpan.
int64_t fanArea(const std::vector<Lattice3>& q, size_t j, size_t k, const Axes& axes) {
  const int64_t u1 = q[j][axes.u] - q[0][axes.u], v1 = q[j][axes.v] - q[0][axes.v];
  const int64_t u2 = q[k][axes.u] - q[0][axes.u], v2 = q[k][axes.v] - q[0][axes.v];
  if (!withinSpan(u1) || !withinSpan(v1) || !withinSpan(u2) || !withinSpan(v2)) return 0;
  return std::abs(u1 * v2 - v1 * u2);
}

// Where the plane through p0, p1 and p2 meets the line (u, v) along axis a, rounded half up;
// nullopt for a plane parallel to a or points beyond kPlaneSpan of p0.
std::optional<int64_t> heightOn(const Lattice3& p0, const Lattice3& p1, const Lattice3& p2,
                                int64_t u, int64_t v, const Axes& axes) {
  Lattice3 d1, d2;
  for (int c = 0; c < 3; ++c) {
    d1[c] = p1[c] - p0[c];
    d2[c] = p2[c] - p0[c];
    if (!withinSpan(d1[c]) || !withinSpan(d2[c])) return std::nullopt;
  }
  const int64_t du = u - p0[axes.u], dv = v - p0[axes.v];
  if (!withinSpan(du) || !withinSpan(dv)) return std::nullopt;
  const auto normal = [&](int c) {
    const int c1 = (c + 1) % 3, c2 = (c + 2) % 3;
    return d1[c1] * d2[c2] - d1[c2] * d2[c1];
  };
  int64_t num = -(normal(axes.u) * du + normal(axes.v) * dv), den = normal(axes.a);
  if (den == 0) return std::nullopt;
  if (den < 0) {
    num = -num;
    den = -den;
  }
  const int64_t offset = floorDiv(2 * num + den, 2 * den);
  if (!withinSpan(offset)) return std::nullopt;
  return p0[axes.a] + offset;
}

// The plane of a coded polygon's widest triangle, and its label: they predict the next
// polygons' of its axis nearby.
struct CodedPlane {
  int axis = 2;
  uint32_t label = 0;
  std::array<Lattice3, 3> points;
};

// The planes coded so far in a chunk, by cell-mask index. A polygon's reference is the first
// plane of its axis in the cell before it along x, then y, then z (all coded before it in
// Z-order).
class CodedPlanes {
 public:
  explicit CodedPlanes(int block_cells)
      : n_(block_cells), by_cell_(static_cast<size_t>(n_ * n_ * n_)) {}
  const CodedPlane* reference(int mask_index, int axis) const {
    const int x = mask_index % n_, y = (mask_index / n_) % n_, z = mask_index / (n_ * n_);
    for (const auto& [before, step] :
         {std::pair{x > 0, 1}, std::pair{y > 0, n_}, std::pair{z > 0, n_ * n_}}) {
      if (!before) continue;
      for (const CodedPlane& c : by_cell_[static_cast<size_t>(mask_index - step)])
        if (c.axis == axis) return &c;
    }
    return nullptr;
  }
  void add(int mask_index, const CodedPlane& plane) {
    by_cell_[static_cast<size_t>(mask_index)].push_back(plane);
  }

 private:
  int n_;
  std::vector<std::vector<CodedPlane>> by_cell_;
};

// A label's model: by whether the normal is along z, and the reference's label (else the
// previous polygon's).
size_t labelContext(int is_z, const CodedPlane* reference, uint32_t previous_label) {
  return static_cast<size_t>(is_z) * 8 + (reference ? reference->label : previous_label);
}

template <typename IO>
bool cornerOffset(IO& io, SymbolModel<5>& symbols, SignedModel& escape, int64_t& offset) {
  uint32_t symbol = offset >= kSymbolLow && offset < kSymbolLow + kEscape
                        ? static_cast<uint32_t>(offset - kSymbolLow)
                        : kEscape;
  if (!io.symbol(symbols, symbol)) return false;
  if (symbol == kEscape) return io.value(escape, offset);
  offset = static_cast<int64_t>(symbol) + kSymbolLow;
  return true;
}

int where(int64_t offset, uint32_t cell_steps) {
  return offset <= 0 ? 0 : (offset >= static_cast<int64_t>(cell_steps) ? 2 : 1);
}

// The vertices after the header; `q` holds vertex-count entries (the decoder's are filled in).
// `reference` (or null) predicts the first vertex along a; `widest` gets the polygon's widest
// triangle, which predicts its neighbours' (none when its vertices span no area).
template <typename IO>
bool codeVertices(IO& io, Models& m, const Lattice3& corner, uint32_t cell_steps, const Axes& axes,
                  const CodedPlane* reference, std::vector<Lattice3>& q,
                  std::optional<std::array<Lattice3, 3>>& widest) {
  for (int r = 0; r < 2; ++r) {
    const int k = r == 0 ? axes.u : axes.v;
    int64_t offset = q[0][k] - corner[k];
    if (!cornerOffset(io, m.first_position[r], m.escape[r], offset)) return false;
    q[0][k] = corner[k] + offset;
  }
  const std::optional<int64_t> on_reference =
      reference ? heightOn(reference->points[0], reference->points[1], reference->points[2],
                           q[0][axes.u], q[0][axes.v], axes)
                : std::nullopt;
  if (on_reference) {
    int64_t residual = q[0][axes.a] - *on_reference;
    if (!io.value(m.first_a_from_reference, residual)) return false;
    q[0][axes.a] = *on_reference + residual;
  } else {
    int64_t first_a = q[0][axes.a] - corner[axes.a];
    if (!cornerOffset(io, m.first_a, m.first_a_escape, first_a)) return false;
    q[0][axes.a] = corner[axes.a] + first_a;
  }
  // The widest triangle (0, j, k) of the vertices so far: its plane predicts the next ones.
  std::array<size_t, 2> fan{};
  int64_t fan_area = 0;
  for (size_t i = 1; i < q.size(); ++i) {
    int u_stayed = 0;
    for (int r = 0; r < 2; ++r) {
      const int k = r == 0 ? axes.u : axes.v;
      const int previous = where(q[i - 1][k] - corner[k], cell_steps);
      const size_t context =
          ((static_cast<size_t>(r) * 3 + previous) * 2 + (r == 1 ? u_stayed : 0)) * 3 +
          std::min<size_t>(i, 3) - 1;
      int same = q[i][k] == q[i - 1][k];
      if (!io.bit(m.same[context], same)) return false;
      if (same) {
        q[i][k] = q[i - 1][k];
      } else {
        int64_t offset = q[i][k] - corner[k];
        if (!cornerOffset(io, m.position[r * 3 + previous], m.escape[r], offset)) return false;
        q[i][k] = corner[k] + offset;
      }
      if (r == 0) u_stayed = same;
    }
    const std::optional<int64_t> predicted =
        fan_area > 0 ? heightOn(q[0], q[fan[0]], q[fan[1]], q[i][axes.u], q[i][axes.v], axes)
                     : std::nullopt;
    const int64_t base = predicted ? *predicted : q[i - 1][axes.a];
    int64_t residual = q[i][axes.a] - base;
    if (!io.value(predicted ? m.da_from_plane : m.da_from_previous, residual)) return false;
    q[i][axes.a] = base + residual;
    for (size_t j = 1; j < i; ++j) {
      const int64_t area = fanArea(q, j, i, axes);
      if (area > fan_area) {
        fan_area = area;
        fan = {j, i};
      }
    }
  }
  if (fan_area > 0) widest = std::array<Lattice3, 3>{q[0], q[fan[0]], q[fan[1]]};
  return true;
}

int normalAxis(const std::vector<Eigen::Vector3f>& vertices) {
  Eigen::Vector3d newell = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < vertices.size(); ++i)
    newell += vertices[i].cast<double>().cross(vertices[(i + 1) % vertices.size()].cast<double>());
  int axis = 2;
  newell.cwiseAbs().maxCoeff(&axis);
  return axis;
}

// The polygon's vertices on the lattice, consecutive duplicates dropped, starting with the one
// nearest the cell corner in the plane (u, v).
StatusOr<std::vector<Lattice3>> latticeVertices(const WirePolygon& polygon, double step_m,
                                                const Lattice3& corner, const Axes& axes) {
  std::vector<Lattice3> q;
  for (const Eigen::Vector3f& v : polygon.vertices_W) {
    const std::optional<Lattice3> point = latticePoint(v, step_m);
    if (!point)
      return invalidArgument("polygon " + std::to_string(polygon.id) +
                             " has a vertex off the lattice");
    if (q.empty() || *point != q.back()) q.push_back(*point);
  }
  while (q.size() > 1 && q.back() == q.front()) q.pop_back();
  if (q.size() > kMaxVertices)
    return invalidArgument("polygon " + std::to_string(polygon.id) + " has more than " +
                           std::to_string(kMaxVertices) + " vertices");
  const auto from_corner = [&](const Lattice3& p) {
    return (p[axes.u] - corner[axes.u]) + (p[axes.v] - corner[axes.v]);
  };
  std::rotate(q.begin(),
              std::min_element(
                  q.begin(), q.end(),
                  [&](const auto& a, const auto& b) { return from_corner(a) < from_corner(b); }),
              q.end());
  return q;
}

}  // namespace

StatusOr<std::string> encodeLatticePolygons(const CellKey& block_origin, int block_cells,
                                            std::span<const CellContent> cells, double step_m,
                                            uint32_t cell_steps) {
  if (cell_steps < 1 || cell_steps > kMaxCellSteps)
    return invalidArgument("cell_steps must be in [1, " + std::to_string(kMaxCellSteps) + "]");
  auto by_index = cellsByMaskIndex(block_origin, block_cells, cells);
  if (!by_index.ok()) return by_index.status();
  std::vector<int> named(by_index->size(), 0);
  for (size_t i = 0; i < named.size(); ++i) {
    const CellContent* cell = (*by_index)[i];
    if (cell == nullptr) continue;
    if (cell->polygons.size() > kMaxPolygonsPerCell)
      return invalidArgument("a cell holds more than " + std::to_string(kMaxPolygonsPerCell) +
                             " polygons");
    named[i] = 1;
  }
  RangeEncoder encoder;
  RangeWriter io{encoder};
  Models m;
  codeNamedCells(io, m.named_cell, block_cells, named);
  uint32_t previous_label = 0;
  IdRuns ids;
  CodedPlanes planes(block_cells);
  uint32_t largest_id = 0;
  for (const CellContent& cell : cells)
    for (const WirePolygon& polygon : cell.polygons) largest_id = std::max(largest_id, polygon.id);
  ids.codeWidth(io, m.id, largest_id);
  for (const int i : zOrder(block_cells)) {
    const CellContent* cell = (*by_index)[static_cast<size_t>(i)];
    if (cell == nullptr) continue;
    auto count = static_cast<uint32_t>(cell->polygons.size());
    io.value(m.polygon_count, count);
    const Lattice3 corner = cellCorner(cell->key, cell_steps);
    for (const WirePolygon& polygon : cell->polygons) {
      const int a = normalAxis(polygon.vertices_W);
      const Axes axes = axesAround(a);
      auto q = latticeVertices(polygon, step_m, corner, axes);
      if (!q.ok()) return q.status();
      int is_z = a == 2, is_y = a == 1;
      io.bit(m.normal_is_z, is_z);
      if (!is_z) io.bit(m.normal_is_y, is_y);
      const CodedPlane* reference = planes.reference(i, a);
      auto label = static_cast<uint32_t>(polygon.label);
      io.symbol(m.label[labelContext(is_z, reference, previous_label)], label);
      previous_label = label;
      int64_t id = polygon.id;
      ids.code(io, m.id, id);
      auto vertices_minus_one = static_cast<uint32_t>(q->size() - 1);
      io.value(m.vertex_count, vertices_minus_one);
      std::optional<std::array<Lattice3, 3>> widest;
      codeVertices(io, m, corner, cell_steps, axes, reference, *q, widest);
      if (widest) planes.add(i, {a, label, *widest});
    }
  }
  return encoder.finish();
}

StatusOr<LatticeDecoded> decodeLatticePolygons(std::string_view code, const CellKey& block_origin,
                                               int block_cells, double step_m, uint32_t cell_steps,
                                               uint32_t polygon_count) {
  LatticeChunkReader chunk("lattice polygon chunk", code);
  RETURN_IF_ERROR(chunk.check(step_m, cell_steps, kMaxCellSteps, block_cells));
  RangeReader& io = chunk.io();
  Models m;
  const int n = block_cells;
  const std::vector<int> named = chunk.namedCells(m.named_cell, n);
  LatticeDecoded out;
  uint32_t previous_label = 0;
  for (int i = 0; i < n * n * n; ++i)
    if (named[static_cast<size_t>(i)]) out.cells.push_back(cellAtMaskIndex(block_origin, n, i));
  IdRuns ids;
  CodedPlanes planes(n);
  if (!ids.codeWidth(io, m.id, 0)) return chunk.corrupt("the id width is out of range");
  std::vector<Lattice3> q;
  for (const int i : zOrder(n)) {
    if (!named[static_cast<size_t>(i)]) continue;
    const CellKey key = cellAtMaskIndex(block_origin, n, i);
    uint32_t count = 0;
    if (!io.value(m.polygon_count, count) || count > kMaxPolygonsPerCell)
      return chunk.corrupt("a cell's polygon count is out of range");
    if (out.polygons.size() + count > polygon_count)
      return chunk.corrupt("holds more than the " + std::to_string(polygon_count) +
                           " polygons it declares");
    const Lattice3 corner = cellCorner(key, cell_steps);
    for (uint32_t p = 0; p < count; ++p) {
      WirePolygon polygon;
      int is_z = 0, is_y = 0;
      io.bit(m.normal_is_z, is_z);
      if (!is_z) io.bit(m.normal_is_y, is_y);
      const Axes axes = axesAround(is_z ? 2 : is_y);
      const CodedPlane* reference = planes.reference(i, axes.a);
      uint32_t label = 0;
      io.symbol(m.label[labelContext(is_z, reference, previous_label)], label);
      if (label >= kLabelCount)
        return chunk.corrupt("label " + std::to_string(label) + " is unknown");
      polygon.label = static_cast<Label>(label);
      previous_label = label;
      int64_t id = 0;
      if (!ids.code(io, m.id, id)) return chunk.corrupt("a polygon id is out of range");
      polygon.id = static_cast<uint32_t>(id);
      uint32_t vertices_minus_one = 0;
      if (!io.value(m.vertex_count, vertices_minus_one) || vertices_minus_one >= kMaxVertices)
        return chunk.corrupt("polygon " + std::to_string(polygon.id) + " has too many vertices");
      q.assign(vertices_minus_one + 1, Lattice3{});
      std::optional<std::array<Lattice3, 3>> widest;
      if (!codeVertices(io, m, corner, cell_steps, axes, reference, q, widest))
        return chunk.corrupt("a vertex is out of range");
      if (widest) planes.add(i, {axes.a, label, *widest});
      for (const Lattice3& point : q) {
        for (int64_t c : point)
          if (c <= -kMaxLattice || c >= kMaxLattice)
            return chunk.corrupt("a vertex is off the lattice");
        polygon.vertices_W.push_back(latticePosition(point, step_m));
      }
      if (chunk.overrun()) return chunk.corrupt("the code is truncated");
      out.polygons.push_back(std::move(polygon));
    }
  }
  if (chunk.overrun()) return chunk.corrupt("the code is truncated");
  if (out.polygons.size() != polygon_count)
    return chunk.corrupt("declares " + std::to_string(polygon_count) + " polygons but holds " +
                         std::to_string(out.polygons.size()));
  return out;
}

}  // namespace flatland::protocol
