#include "mapping/polygon_map.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

namespace flatland::mapping {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// Where a keyframe's points go: into W, and into the cell holding them. Inline and call-free,
// so a loop over many points keeps the rotation, translation and scale in registers.
class PixelLocator {
 public:
  PixelLocator(const Pose& T_W_C, const MappingConfig& config)
      : R_W_C_(T_W_C.rotationMatrix().cast<float>()),
        t_W_C_(T_W_C.translation().cast<float>()),
        max_range2_(static_cast<float>(config.max_range_m * config.max_range_m)),
        cells_per_m_(1.0 / config.cell_size_m) {
    // Every point within range is in packable range when the camera's reach is, with a cell
    // to spare for float rounding: then no point needs the test.
    const Eigen::Array3d reach_cells =
        (T_W_C.translation().array().abs() + config.max_range_m) * cells_per_m_;
    reach_packable_ = (reach_cells < CellKey::kMaxAbsCoordinate - 1).all();
  }
  // The packed key of the point's cell, with the point in W; kNoCell when it is beyond range
  // or not finite, or its cell out of packable range.
  uint64_t keyOf(const Eigen::Vector3f& p_C, Eigen::Vector3f& p_W) const {
    p_W = R_W_C_ * p_C + t_W_C_;
    // Also false when a coordinate is NaN or infinite.
    if (!(p_C.squaredNorm() <= max_range2_)) return kNoCell;
    const Eigen::Vector3d p_cells = p_W.cast<double>() * cells_per_m_;
    return reach_packable_ ? CellKey::packedOfScaledInRange(p_cells)
                           : CellKey::packedOfScaled(p_cells);
  }

 private:
  Eigen::Matrix3f R_W_C_;
  Eigen::Vector3f t_W_C_;
  float max_range2_;
  double cells_per_m_;
  bool reach_packable_;  // every point within range is in packable range
};

}  // namespace

PolygonMap::PolygonMap(const MappingConfig& config)
    : config_(config),
      merge_cos_(std::cos(config.merge_angle_deg * kDegToRad)),
      point_cells_per_axis_(
          std::max(1, static_cast<int>(
                          std::ceil(config.cell_size_m / config.hybrid.point_cell_size_m - 1e-9)))),
      inverse_point_cell_size_(static_cast<float>(1.0 / config.hybrid.point_cell_size_m)),
      local_builder_(config),
      labels_(config) {}

const MapCell* PolygonMap::cell(const CellKey& key) const {
  const auto it = cells_.find(key);
  return it == cells_.end() ? nullptr : &it->second;
}

bool PolygonMap::similar(const ConvexPolygon& a, const ConvexPolygon& b) const {
  return a.plane().normal().dot(b.plane().normal()) > merge_cos_ &&
         polygonDistance(a, b) < config_.merge_distance_m;
}

void PolygonMap::touch(const CellKey& key, MapCell& cell) {
  if (cell.version == version_) return;
  cell.version = version_;
  change_log_.emplace_back(version_, key);
}

CellDecomposition decomposeKeyframe(const Keyframe& keyframe, const MappingConfig& config) {
  const PixelLocator locator(keyframe.T_W_C, config);
  const bool colored = keyframe.colors.size() == keyframe.points_C.size();
  // Organized clouds are subsampled on their pixel grid; unorganized ones are taken whole.
  const bool organized = keyframe.width > 0 && keyframe.points_C.size() % keyframe.width == 0;
  const size_t stride = organized ? static_cast<size_t>(config.point_stride) : 1;
  const size_t width = organized ? static_cast<size_t>(keyframe.width) : keyframe.points_C.size();
  const size_t rows = width > 0 ? keyframe.points_C.size() / width : 0;
  const bool densify = stride > 1 && config.densify_below_points > 0;
  const bool thin = organized && config.thin_above_points > 0;
  const size_t grid_cols = (width + stride - 1) / stride;
  const size_t grid_rows = (rows + stride - 1) / stride;
  // Grid pixel g is on grid row g / grid_cols and column g % grid_cols; the loops keep both
  // rather than divide.
  auto grid_pixel = [&](size_t grid_row, size_t grid_col) {
    return grid_row * stride * width + grid_col * stride;
  };
  auto on_even_lines = [](size_t grid_row, size_t grid_col) {
    return grid_row % 2 == 0 && grid_col % 2 == 0;
  };

  // The grid's points in W and their cells' keys.
  std::vector<Eigen::Vector3f> grid_point_W(grid_rows * grid_cols);
  std::vector<uint64_t> grid_key(grid_rows * grid_cols);
  for (size_t grid_row = 0, g = 0; grid_row < grid_rows; ++grid_row) {
    for (size_t grid_col = 0; grid_col < grid_cols; ++grid_col, ++g) {
      grid_key[g] =
          locator.keyOf(keyframe.points_C[grid_pixel(grid_row, grid_col)], grid_point_W[g]);
    }
  }
  // Their cells' numbers (-1: unusable), and per cell the grid's points and (when thinning)
  // those on every other grid row and column.
  CellNumbering numbering(grid_rows * grid_cols / 16);
  std::vector<int32_t> grid_cell(grid_rows * grid_cols);
  std::vector<uint32_t> grid_count, even_count;  // per cell number
  for (size_t grid_row = 0, g = 0; grid_row < grid_rows; ++grid_row) {
    for (size_t grid_col = 0; grid_col < grid_cols; ++grid_col, ++g) {
      const int32_t number = grid_key[g] == kNoCell ? -1 : numbering.numberOf(grid_key[g]);
      grid_cell[g] = number;
      if (number < 0) continue;
      // Only this pass has numbered cells yet, so a new number is the next one.
      if (static_cast<size_t>(number) == grid_count.size()) {
        grid_count.push_back(0);
        even_count.push_back(0);
      }
      ++grid_count[number];
      if (thin && on_even_lines(grid_row, grid_col)) ++even_count[number];
    }
  }
  // What a cell takes of each grid pixel's stride x stride block, by its grid count: a sparse
  // cell every pixel, a dense one the grid pixels of every other grid row and column (each
  // standing for 4), the others their grid pixel.
  enum Block : uint8_t { kGridPixel, kEveryPixel, kThinned };
  std::vector<Block> block(grid_count.size(), kGridPixel);  // per cell number
  std::vector<uint32_t> taken_count(grid_count.size());     // per cell number
  for (size_t n = 0; n < grid_count.size(); ++n) {
    if (densify && grid_count[n] < static_cast<uint32_t>(config.densify_below_points)) {
      block[n] = kEveryPixel;
    } else if (thin && grid_count[n] > static_cast<uint32_t>(config.thin_above_points)) {
      block[n] = kThinned;
    }
    taken_count[n] = block[n] == kThinned ? even_count[n] : grid_count[n];
  }

  // The other pixels of sparse cells' blocks, in pixel order (row by row), their points and
  // cells (-1: unusable).
  std::vector<uint32_t> extra_pixel;
  std::vector<uint32_t> dense_cols;  // of one grid row's sparse cells' blocks
  for (size_t grid_row = 0; grid_row < grid_rows && densify; ++grid_row) {
    dense_cols.clear();
    for (size_t grid_col = 0; grid_col < grid_cols; ++grid_col) {
      const int32_t number = grid_cell[grid_row * grid_cols + grid_col];
      if (number >= 0 && block[number] == kEveryPixel) dense_cols.push_back(grid_col);
    }
    for (size_t row = grid_row * stride; row < std::min(rows, (grid_row + 1) * stride); ++row) {
      for (const uint32_t grid_col : dense_cols) {
        const size_t first_col = grid_col * stride;
        for (size_t col = first_col; col < std::min(width, first_col + stride); ++col) {
          if (row == grid_row * stride && col == first_col) continue;  // the grid pixel
          extra_pixel.push_back(static_cast<uint32_t>(row * width + col));
        }
      }
    }
  }
  std::vector<Eigen::Vector3f> extra_point_W(extra_pixel.size());
  std::vector<uint64_t> extra_key(extra_pixel.size());
  for (size_t e = 0; e < extra_pixel.size(); ++e)
    extra_key[e] = locator.keyOf(keyframe.points_C[extra_pixel[e]], extra_point_W[e]);
  std::vector<int32_t> extra_cell(extra_pixel.size());
  for (size_t e = 0; e < extra_pixel.size(); ++e) {
    const int32_t number = extra_key[e] == kNoCell ? -1 : numbering.numberOf(extra_key[e]);
    extra_cell[e] = number;
    if (number < 0) continue;
    if (static_cast<size_t>(number) == taken_count.size()) taken_count.push_back(0);
    ++taken_count[number];
  }

  // Scattered into their cells in pixel order, so that each cell's points keep the order
  // RMSAC's sampling saw before: the grid's points merged with the extra ones.
  CellDecomposition out;
  const bool weighted = densify || thin;
  std::vector<uint32_t> next_slot = layOutCells(numbering, taken_count, colored, weighted, out);
  auto put = [&](size_t pixel, const Eigen::Vector3f& p_W, int32_t number, uint8_t weight) {
    if (number < 0) return;
    const uint32_t slot = next_slot[number]++;
    out.points_W[slot] = p_W;
    if (colored) out.colors[slot] = keyframe.colors[pixel];
    if (weighted) out.support_weight[slot] = weight;
  };
  size_t extra = 0;
  for (size_t grid_row = 0, g = 0; grid_row < grid_rows; ++grid_row) {
    for (size_t grid_col = 0; grid_col < grid_cols; ++grid_col, ++g) {
      const int32_t number = grid_cell[g];
      if (number < 0) continue;
      if (block[number] == kThinned && !on_even_lines(grid_row, grid_col)) continue;
      const size_t pixel = grid_pixel(grid_row, grid_col);
      for (; extra < extra_pixel.size() && extra_pixel[extra] < pixel; ++extra)
        put(extra_pixel[extra], extra_point_W[extra], extra_cell[extra], 0);
      put(pixel, grid_point_W[g], number, block[number] == kThinned ? 4 : 1);
    }
  }
  for (; extra < extra_pixel.size(); ++extra)
    put(extra_pixel[extra], extra_point_W[extra], extra_cell[extra], 0);
  return out;
}

UpdateStats PolygonMap::integrate(const Keyframe& keyframe) {
  ++version_;
  UpdateStats stats;
  auto lap = std::chrono::steady_clock::now();
  auto lap_ms = [&lap] {  // since the last lap
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - lap).count();
    lap = now;
    return ms;
  };
  const CellDecomposition decomposition = decomposeKeyframe(keyframe, config_);
  stats.times.decompose_ms = lap_ms();

  std::vector<LocalPolygon> local =
      local_builder_.build(decomposition, static_cast<uint32_t>(keyframe.id));
  stats.local_polygons = local.size();
  const Eigen::Vector3d camera_W = keyframe.T_W_C.translation();
  for (LocalPolygon& lp : local) {
    // Normals face the camera that saw the surface, so the two sides of a slab stay apart.
    if (lp.polygon.plane().signedDistance(camera_W) < 0)
      lp.polygon = std::move(lp.polygon).flipped();
  }
  stats.times.local_model_ms = lap_ms();
  std::vector<CellKey> updated;
  for (const LocalPolygon& lp : local) updated.push_back(lp.cell);
  // Polygons that stay new get their ids in Z-order of their cells: those a keyframe adds to
  // a block of cells carry consecutive ids, which the wire codes in a few bits each. The
  // order is sorted, not the polygons, which are large to move.
  std::vector<std::pair<uint64_t, uint32_t>> z_order;  // (Morton code, index in local)
  z_order.reserve(local.size());
  for (uint32_t i = 0; i < local.size(); ++i) z_order.emplace_back(local[i].cell.mortonCode(), i);
  std::sort(z_order.begin(), z_order.end());
  for (const auto& [code, i] : z_order) {
    LocalPolygon& lp = local[i];
    merge(lp.cell,
          MapPolygon{0, std::move(lp.polygon), lp.support, Label::kUnknown, version_, keyframe.id},
          stats);
  }
  stats.times.merge_ms = lap_ms();
  refine(updated, stats);
  stats.times.refine_ms = lap_ms();
  addSurfels(decomposition, keyframe.id);
  stats.times.points_ms = lap_ms();
  relabel(changedSince(version_ - 1), stats);
  stats.times.labels_ms = lap_ms();
  stats.cells_changed = changedSince(version_ - 1).size();
  if (change_log_.size() > 2 * cells_.size() + 1024) compactChangeLog();
  return stats;
}

void PolygonMap::merge(const CellKey& key, MapPolygon candidate, UpdateStats& stats) {
  MapCell& cell = cells_[key];
  for (MapPolygon& global : cell.polygons) {
    if (!similar(global.polygon, candidate.polygon)) continue;
    const std::array<const ConvexPolygon*, 2> pair = {&global.polygon, &candidate.polygon};
    const std::array<double, 2> supports = {static_cast<double>(global.support),
                                            static_cast<double>(candidate.support)};
    auto merged = weightedAverage(pair, supports, config_.hull_tolerance_m);
    if (!merged.ok()) continue;
    global.polygon = std::move(*merged);
    global.support += candidate.support;
    global.version = version_;
    touch(key, cell);
    ++stats.merged;
    return;
  }
  candidate.version = version_;
  if (cell.polygons.size() < static_cast<size_t>(config_.n_poly)) {
    candidate.id = next_polygon_id_++;
    cell.polygons.push_back(std::move(candidate));
    ++stats.added;
  } else {
    // Dissimilar and no room: the larger support stays.
    auto weakest = std::min_element(
        cell.polygons.begin(), cell.polygons.end(),
        [](const MapPolygon& a, const MapPolygon& b) { return a.support < b.support; });
    if (weakest->support >= candidate.support) return;
    candidate.id = next_polygon_id_++;
    *weakest = std::move(candidate);
    ++stats.replaced;
  }
  touch(key, cell);
}

void PolygonMap::addSurfels(const CellDecomposition& d, uint64_t keyframe_id) {
  const bool colored = !d.colors.empty();
  // Pixels a sparse cell took between the stride grid's serve its plane fit: the grid alone
  // already puts a pixel in every point cell there (every 2nd pixel is 1.1 cm apart at 3 m).
  auto surfel_point = [&](uint32_t i) {
    return d.support_weight.empty() || d.support_weight[i] != 0;
  };
  // The keyframe's points per surfel of a cell, summed, then folded into the running means:
  // the mean that adding them one at a time gives, with a division per surfel, not per point.
  // Scalars, not Eigen 3-vectors, which the compiler shuffles through SSE registers point by
  // point; colours in integers (exact, as the float sums were: under 2^24).
  struct Sum {
    float x = 0, y = 0, z = 0;
    uint32_t r = 0, g = 0, b = 0;
    uint32_t count = 0;
  };
  std::vector<Sum> sums;  // per surfel of the cell
  for (size_t c = 0; c < d.cells.size(); ++c) {
    // A cell of such pixels alone gets no surfels and, unless it gets a polygon, no entry.
    bool any = false;
    for (uint32_t i = d.offsets[c]; i < d.offsets[c + 1] && !any; ++i) any = surfel_point(i);
    if (!any) continue;
    MapCell& cell = cells_[d.cells[c]];
    std::array<int16_t, 256> slot;  // point cell index -> position in cell.surfels, or -1
    slot.fill(-1);
    for (size_t s = 0; s < cell.surfels.size(); ++s)
      slot[cell.surfels[s].subcell] = static_cast<int16_t>(s);
    sums.assign(cell.surfels.size(), Sum{});
    const Eigen::Vector3f corner_W = d.cells[c].minCorner(config_.cell_size_m).cast<float>();
    for (uint32_t i = d.offsets[c]; i < d.offsets[c + 1]; ++i) {
      if (!surfel_point(i)) continue;
      const Eigen::Vector3f& p = d.points_W[i];
      const uint8_t index = subcellIndex(p - corner_W);
      if (slot[index] < 0) {
        if (cell.surfels.size() >= static_cast<size_t>(config_.hybrid.max_points_per_cell)) {
          continue;
        }
        slot[index] = static_cast<int16_t>(cell.surfels.size());
        cell.surfels.push_back(Surfel{});
        cell.surfels.back().subcell = index;
        cell.surfels.back().keyframe_id = static_cast<uint32_t>(keyframe_id);
        sums.emplace_back();
      }
      Sum& sum = sums[slot[index]];
      sum.x += p.x(), sum.y += p.y(), sum.z += p.z();
      if (colored) sum.r += d.colors[i].r, sum.g += d.colors[i].g, sum.b += d.colors[i].b;
      ++sum.count;
    }
    Eigen::Vector3f normal = Eigen::Vector3f::Zero();
    if (!cell.polygons.empty())
      normal = cell.polygons.front().polygon.plane().normal().cast<float>();
    bool changed = false;
    for (size_t s = 0; s < sums.size(); ++s) {
      const Sum& sum = sums[s];
      if (sum.count == 0) continue;
      // Running means: revisits refine the surfel instead of adding a duplicate.
      Surfel& surfel = cell.surfels[s];
      const auto added = static_cast<float>(sum.count);
      surfel.count += sum.count;
      const float w = 1.0f / static_cast<float>(surfel.count);
      surfel.position_W += w * (Eigen::Vector3f(sum.x, sum.y, sum.z) - added * surfel.position_W);
      if (colored) {
        const Eigen::Vector3f color_sum(static_cast<float>(sum.r), static_cast<float>(sum.g),
                                        static_cast<float>(sum.b));
        surfel.color += w * (color_sum - added * surfel.color);
      }
      surfel.normal_W = normal;
      changed = true;
    }
    if (changed) touch(d.cells[c], cell);
  }
}

void PolygonMap::relabel(std::span<const CellKey> changed, UpdateStats& stats) {
  for (const LabelChange& change : labels_.update(cells_, changed)) {
    MapCell& cell = cells_.at(change.cell);
    const auto polygon =
        std::find_if(cell.polygons.begin(), cell.polygons.end(),
                     [&](const MapPolygon& p) { return p.id == change.polygon_id; });
    polygon->label = change.label;
    polygon->version = version_;
    touch(change.cell, cell);
    ++stats.relabelled;
  }
}

std::vector<CellKey> PolygonMap::changedSince(uint64_t since) const {
  const auto first =
      std::upper_bound(change_log_.begin(), change_log_.end(), since,
                       [](uint64_t v, const auto& entry) { return v < entry.first; });
  // Cells stay once made, and touch() logs each cell's version as it sets it, so an entry is
  // a cell's latest when it carries the cell's version: the list has each cell once, without
  // a set of those seen.
  std::vector<CellKey> out;
  for (auto it = first; it != change_log_.end(); ++it) {
    if (cells_.at(it->second).version == it->first) out.push_back(it->second);
  }
  return out;
}

void PolygonMap::compactChangeLog() {
  // Keep each cell's latest entry only.
  std::vector<std::pair<uint64_t, CellKey>> kept;
  kept.reserve(cells_.size());
  for (const auto& entry : change_log_) {
    const auto it = cells_.find(entry.second);
    if (it != cells_.end() && it->second.version == entry.first) kept.push_back(entry);
  }
  change_log_ = std::move(kept);
}

size_t PolygonMap::polygonCount() const {
  size_t n = 0;
  for (const auto& [key, cell] : cells_) n += cell.polygons.size();
  return n;
}

size_t PolygonMap::surfelCount() const {
  size_t n = 0;
  for (const auto& [key, cell] : cells_) n += cell.surfels.size();
  return n;
}

size_t PolygonMap::memoryBytes() const {
  // A hash node holds the key, the cell and a next pointer (plus the cached hash).
  constexpr size_t kNodeOverhead = 2 * sizeof(void*);
  size_t bytes = cells_.bucket_count() * sizeof(void*) +
                 change_log_.capacity() * sizeof(change_log_[0]) + labels_.memoryBytes();
  for (const auto& [key, cell] : cells_) {
    bytes += sizeof(std::pair<const CellKey, MapCell>) + kNodeOverhead;
    bytes +=
        cell.polygons.capacity() * sizeof(MapPolygon) + cell.surfels.capacity() * sizeof(Surfel);
    for (const auto& p : cell.polygons) {
      bytes += p.polygon.vertices2d().capacity() * sizeof(Eigen::Vector2d) +
               p.polygon.vertices3d().capacity() * sizeof(Eigen::Vector3d);
    }
  }
  return bytes;
}

void PolygonMap::restore(CellMap cells, uint64_t version, uint64_t next_polygon_id) {
  cells_ = std::move(cells);
  version_ = version;
  change_log_.clear();
  next_polygon_id_ = 1;
  for (const auto& [key, cell] : cells_) {
    change_log_.emplace_back(cell.version, key);
    for (const auto& p : cell.polygons) next_polygon_id_ = std::max(next_polygon_id_, p.id + 1);
  }
  next_polygon_id_ = std::max(next_polygon_id_, next_polygon_id);
  std::sort(change_log_.begin(), change_log_.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  labels_.clear();
  std::vector<CellKey> all;
  for (const auto& [key, cell] : cells_) all.push_back(key);
  UpdateStats ignored;
  relabel(all, ignored);
}

std::vector<CellSnapshot> changedCells(const PolygonMap& map, uint64_t since) {
  std::vector<CellSnapshot> changed;
  for (const CellKey& key : map.changedSince(since)) {
    const MapCell* cell = map.cell(key);
    changed.emplace_back(key, cell ? std::make_shared<const MapCell>(*cell) : nullptr);
  }
  return changed;
}

}  // namespace flatland::mapping
