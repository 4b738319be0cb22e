#include "mapping/local_model.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace flatland::mapping {

CellNumbering::CellNumbering(size_t expected_cells) { number_of_key_.clear(expected_cells); }

std::vector<uint32_t> layOutCells(const CellNumbering& numbering,
                                  std::span<const uint32_t> point_count, bool colored,
                                  bool weighted, CellDecomposition& out) {
  // The cells in key order, their points in their own order after them: the result of sorting
  // (key, index) pairs, in linear time (the sort took a fifth of the map update).
  const std::vector<uint64_t>& keys = numbering.keys();
  std::vector<uint32_t> by_key;
  by_key.reserve(point_count.size());
  for (uint32_t number = 0; number < point_count.size(); ++number) {
    if (point_count[number] > 0) by_key.push_back(number);
  }
  std::sort(by_key.begin(), by_key.end(),
            [&](uint32_t a, uint32_t b) { return keys[a] < keys[b]; });

  std::vector<uint32_t> first_slot(point_count.size());  // per cell number
  out.cells.reserve(by_key.size());
  out.offsets.reserve(by_key.size() + 1);
  uint32_t total = 0;
  for (uint32_t number : by_key) {
    out.cells.push_back(CellKey::unpack(keys[number]));
    out.offsets.push_back(total);
    first_slot[number] = total;
    total += point_count[number];
  }
  out.offsets.push_back(total);
  out.points_W.resize(total);
  if (colored) out.colors.resize(total);
  if (weighted) out.support_weight.resize(total);
  return first_slot;
}

CellDecomposition decompose(std::span<const Eigen::Vector3f> points_W, std::span<const Rgb8> colors,
                            double cell_size_m, std::span<const uint8_t> support_weight) {
  const bool colored = colors.size() == points_W.size();
  const bool weighted = support_weight.size() == points_W.size();
  const double cells_per_m = 1.0 / cell_size_m;
  CellNumbering numbering(points_W.size() / 16);
  std::vector<int32_t> numbers(points_W.size());
  std::vector<uint32_t> count;  // per cell number
  for (size_t i = 0; i < points_W.size(); ++i) {
    const uint64_t key = packedCellOf(points_W[i], cells_per_m);
    numbers[i] = key == kNoCell ? -1 : numbering.numberOf(key);
    if (numbers[i] < 0) continue;
    // Numbers come in order, so a new one is the next.
    if (static_cast<size_t>(numbers[i]) == count.size()) count.push_back(0);
    ++count[numbers[i]];
  }
  CellDecomposition out;
  std::vector<uint32_t> next_slot = layOutCells(numbering, count, colored, weighted, out);
  for (size_t i = 0; i < points_W.size(); ++i) {
    if (numbers[i] < 0) continue;
    const uint32_t slot = next_slot[numbers[i]]++;
    out.points_W[slot] = points_W[i];
    if (colored) out.colors[slot] = colors[i];
    if (weighted) out.support_weight[slot] = support_weight[i];
  }
  return out;
}

LocalModelBuilder::LocalModelBuilder(const MappingConfig& config) : config_(config) {}

std::vector<LocalPolygon> LocalModelBuilder::build(const CellDecomposition& cells, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<LocalPolygon> out;
  // A cell's points not yet explained by a plane, with their weights; the first plane is
  // sought in the cell's own arrays, later ones in copies without the inliers.
  std::vector<Eigen::Vector3f> remaining;
  std::vector<uint8_t> remaining_weight;
  for (size_t c = 0; c < cells.cells.size(); ++c) {
    const uint32_t begin = cells.offsets[c], end = cells.offsets[c + 1];
    if (end - begin <= static_cast<uint32_t>(config_.n_min)) continue;
    std::span<const Eigen::Vector3f> points(cells.points_W.data() + begin, end - begin);
    std::span<const uint8_t> weights;
    if (!cells.support_weight.empty()) weights = {cells.support_weight.data() + begin, end - begin};
    for (int k = 0; k < config_.n_poly && points.size() > static_cast<size_t>(config_.n_min); ++k) {
      const RmsacResult fit = fitPlaneRmsac(points, config_.rmsac_inlier_m,
                                            config_.rmsac_iterations, config_.rmsac_pretest, rng);
      if (!fit.found || fit.inliers.size() <= static_cast<size_t>(config_.n_min)) break;
      if (fit.minor_spread_m < config_.min_polygon_width_m) break;  // a sliver: plane undetermined
      int64_t support = 0;
      for (uint32_t i : fit.inliers) support += weights.empty() ? 1 : weights[i];
      // The hull traced to within the simplification's tolerance, in linear time, and
      // simplified to it.
      auto polygon = ConvexPolygon::fromPoints(Plane(fit.normal, fit.offset), points, fit.inliers,
                                               config_.hull_tolerance_m);
      if (polygon.ok()) {
        out.push_back({cells.cells[c], std::move(*polygon), std::max<int64_t>(support, 1)});
      }
      if (k + 1 == config_.n_poly) break;
      // Drop the inliers and look for the next plane in what is left.
      std::vector<bool> used(points.size(), false);
      for (uint32_t i : fit.inliers) used[i] = true;
      std::vector<Eigen::Vector3f> kept;
      std::vector<uint8_t> kept_weight;
      for (size_t i = 0; i < points.size(); ++i) {
        if (used[i]) continue;
        kept.push_back(points[i]);
        if (!weights.empty()) kept_weight.push_back(weights[i]);
      }
      remaining = std::move(kept);
      remaining_weight = std::move(kept_weight);
      points = remaining;
      weights = remaining_weight;
    }
  }
  return out;
}

}  // namespace flatland::mapping
