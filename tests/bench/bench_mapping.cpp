// Map update per 640x480 keyframe on synthetic:two_level (stereo noise, true poses), side by
// side with the obvious PCL implementations of the same steps:
//  - Flatland: decomposition into cells, local model (per-cell RMSAC + hull) and the full
//    update (merge, refinement, labels, points);
//  - PCL decomposition: pcl::transformPointCloud of the stride grid's pixels, then
//    pcl::octree::OctreePointCloudPointVector with cell-sized leaves (PCL centres its grid on
//    the points' box, so they are not the map's cells: the same work on a shifted grid),
//    beside our decomposition of those pixels alone;
//  - PCL per cell: pcl::RandomizedMEstimatorSampleConsensus + pcl::ProjectInliers +
//    pcl::ConvexHull on the same cells;
//  - PCL organized multi-plane segmentation (integral-image normals +
//    pcl::OrganizedMultiPlaneSegmentation) on the organized cloud of the stride grid's pixels,
//    the points Flatland's decomposition keeps, beside Flatland's decomposition and local
//    model together (the work from a keyframe's points to its planar polygons);
//  - the labels step on a map that has grown (synthetic:loop, 140 keyframes, about 10k
//    polygons), kept up to date from update to update, beside labelling the whole map afresh
//    at every update, as JFR 2009 does.
#include <benchmark/benchmark.h>
#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/filters/project_inliers.h>
#include <pcl/octree/octree_pointcloud_pointvector.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/rmsac.h>
#include <pcl/sample_consensus/sac_model_plane.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>
#include <pcl/surface/convex_hull.h>

#include <array>
#include <cstdio>
#include <map>
#include <sstream>

#include "mapping/polygon_map.h"
#include "sensors/synthetic_source.h"
#include "stereo/stereo_matcher.h"

namespace flatland::mapping {
namespace {

struct KeyframeData {
  Pose T_W_C;
  sensors::PointCloud cloud;
  CellDecomposition cells;  // what the local model works on
};

const MappingConfig& config() {
  static const MappingConfig c;
  return c;
}

const std::vector<KeyframeData>& keyframes() {
  static const std::vector<KeyframeData> data = [] {
    std::vector<KeyframeData> out;
    auto source = sensors::SyntheticSource::open(
        std::string(FLATLAND_SOURCE_DIR) + "/config/worlds/two_level.yaml",
        sensors::SyntheticNoiseConfig{}, 0);
    FLATLAND_CHECK(source.ok(), source.status().toString());
    sensors::Frame frame;
    for (int64_t k = 0; (*source)->next(frame).value() && out.size() < 40; k += 18) {
      (*source)->seek(k + 18);
      KeyframeData kf{*frame.T_W_C_true,
                      stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color),
                      {}};
      kf.cells = decomposeKeyframe(
          Keyframe{static_cast<uint64_t>(k), kf.T_W_C, kf.cloud.points_C, {}, kf.cloud.width},
          config());
      out.push_back(std::move(kf));
    }
    return out;
  }();
  return data;
}

// The keyframe's points transformed, subsampled and grouped by cell: as the full update does
// (with colours, sparse cells' extra pixels), or only the stride grid's pixels without colours,
// the work of the PCL peer below.
void decompositionBenchmark(benchmark::State& state, bool grid_only) {
  const auto& kfs = keyframes();
  MappingConfig grid_config = config();
  grid_config.densify_below_points = 0;
  grid_config.thin_above_points = 0;
  size_t i = 0, points = 0, cells = 0;
  for (auto _ : state) {
    const KeyframeData& kf = kfs[i % kfs.size()];
    const std::span<const Rgb8> colors = grid_only ? std::span<const Rgb8>{} : kf.cloud.colors;
    const CellDecomposition d =
        decomposeKeyframe(Keyframe{i, kf.T_W_C, kf.cloud.points_C, colors, kf.cloud.width},
                          grid_only ? grid_config : config());
    points += d.points_W.size();
    cells += d.cells.size();
    ++i;
  }
  state.counters["points_per_keyframe"] = static_cast<double>(points) / state.iterations();
  state.counters["cells_per_keyframe"] = static_cast<double>(cells) / state.iterations();
}
void BM_FlatlandDecomposition(benchmark::State& state) { decompositionBenchmark(state, false); }
void BM_FlatlandDecompositionGridOnly(benchmark::State& state) {
  decompositionBenchmark(state, true);
}

// The PCL peer of the grid-only decomposition: the stride grid's pixels within range.
void BM_PclTransformOctreeCells(benchmark::State& state) {
  const auto& kfs = keyframes();
  const double size_m = config().cell_size_m;
  const auto stride = static_cast<size_t>(config().point_stride);
  const auto max_range2 = static_cast<float>(config().max_range_m * config().max_range_m);
  size_t i = 0, points = 0, cells = 0;
  pcl::Indices indices;
  for (auto _ : state) {
    const KeyframeData& kf = kfs[i++ % kfs.size()];
    const size_t width = kf.cloud.width, rows = kf.cloud.points_C.size() / width;
    pcl::PointCloud<pcl::PointXYZ> grid_C;
    for (size_t row = 0; row < rows; row += stride) {
      for (size_t col = 0; col < width; col += stride) {
        const Eigen::Vector3f& p = kf.cloud.points_C[row * width + col];
        if (p.squaredNorm() <= max_range2) grid_C.push_back({p.x(), p.y(), p.z()});
      }
    }
    auto grid_W = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    pcl::transformPointCloud(grid_C, *grid_W, kf.T_W_C.matrix().cast<float>());
    pcl::octree::OctreePointCloudPointVector<pcl::PointXYZ> octree(size_m);
    octree.setInputCloud(grid_W);
    octree.addPointsFromInputCloud();
    for (auto leaf = octree.leaf_depth_begin(); leaf != octree.leaf_depth_end(); ++leaf) {
      indices.clear();
      leaf.getLeafContainer().getPointIndices(indices);
      points += indices.size();
      ++cells;
    }
  }
  state.counters["points_per_keyframe"] = static_cast<double>(points) / state.iterations();
  state.counters["cells_per_keyframe"] = static_cast<double>(cells) / state.iterations();
}

void BM_FlatlandLocalModel(benchmark::State& state) {
  const auto& kfs = keyframes();
  LocalModelBuilder builder(config());
  size_t i = 0, polygons = 0;
  for (auto _ : state) {
    const size_t k = i++ % kfs.size();
    polygons += builder.build(kfs[k].cells, static_cast<uint32_t>(k)).size();
  }
  state.counters["polygons_per_keyframe"] = static_cast<double>(polygons) / state.iterations();
}

void BM_PclPerCellRmsacHull(benchmark::State& state) {
  const auto& kfs = keyframes();
  size_t i = 0, polygons = 0;
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  for (auto _ : state) {
    const CellDecomposition& d = kfs[i++ % kfs.size()].cells;
    for (size_t c = 0; c < d.cells.size(); ++c) {
      const uint32_t begin = d.offsets[c], end = d.offsets[c + 1];
      if (end - begin <= static_cast<uint32_t>(config().n_min)) continue;
      auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
      for (uint32_t k = begin; k < end; ++k) {
        cloud->push_back({d.points_W[k].x(), d.points_W[k].y(), d.points_W[k].z()});
      }
      auto model = std::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(cloud);
      pcl::RandomizedMEstimatorSampleConsensus<pcl::PointXYZ> rmsac(model, config().rmsac_inlier_m);
      rmsac.setMaxIterations(config().rmsac_iterations);
      if (!rmsac.computeModel()) continue;
      pcl::Indices inliers;
      rmsac.getInliers(inliers);
      Eigen::VectorXf coefficients;
      rmsac.getModelCoefficients(coefficients);
      if (inliers.size() <= static_cast<size_t>(config().n_min)) continue;
      auto plane = std::make_shared<pcl::ModelCoefficients>();
      plane->values.assign(coefficients.data(), coefficients.data() + 4);
      auto inlier_indices = std::make_shared<pcl::PointIndices>();
      inlier_indices->indices = inliers;
      pcl::ProjectInliers<pcl::PointXYZ> project;
      project.setModelType(pcl::SACMODEL_PLANE);
      project.setInputCloud(cloud);
      project.setIndices(inlier_indices);
      project.setModelCoefficients(plane);
      auto projected = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
      project.filter(*projected);
      pcl::ConvexHull<pcl::PointXYZ> hull;
      hull.setDimension(2);
      hull.setInputCloud(projected);
      pcl::PointCloud<pcl::PointXYZ> vertices;
      hull.reconstruct(vertices);
      polygons += vertices.size() >= 3 ? 1 : 0;
    }
  }
  state.counters["polygons_per_keyframe"] = static_cast<double>(polygons) / state.iterations();
}

// Depth change factor 0.02, normal smoothing 10 px and 200 inliers at full resolution, scaled
// to the stride grid; Flatland's merge angle and distance.
void BM_PclOrganizedMultiPlane(benchmark::State& state) {
  const auto& kfs = keyframes();
  const auto stride = static_cast<size_t>(config().point_stride);
  size_t i = 0, regions = 0, points = 0;
  for (auto _ : state) {
    const sensors::PointCloud& c = kfs[i++ % kfs.size()].cloud;
    const size_t rows = c.points_C.size() / c.width;
    const size_t grid_width = (c.width + stride - 1) / stride;
    const size_t grid_height = (rows + stride - 1) / stride;
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>(grid_width, grid_height);
    for (size_t row = 0; row < grid_height; ++row) {
      for (size_t col = 0; col < grid_width; ++col) {
        const Eigen::Vector3f& p = c.points_C[row * stride * c.width + col * stride];
        (*cloud)(col, row) = {p.x(), p.y(), p.z()};
      }
    }
    points += cloud->size();
    cloud->is_dense = false;
    pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
    ne.setMaxDepthChangeFactor(0.02f);
    ne.setNormalSmoothingSize(10.0f / static_cast<float>(stride));
    ne.setInputCloud(cloud);
    auto normals = std::make_shared<pcl::PointCloud<pcl::Normal>>();
    ne.compute(*normals);
    pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
    mps.setMinInliers(static_cast<unsigned>(200 / (stride * stride)));
    mps.setAngularThreshold(static_cast<float>(config().merge_angle_deg * M_PI / 180));
    mps.setDistanceThreshold(static_cast<float>(config().merge_distance_m));
    mps.setInputNormals(normals);
    mps.setInputCloud(cloud);
    std::vector<pcl::PlanarRegion<pcl::PointXYZ>,
                Eigen::aligned_allocator<pcl::PlanarRegion<pcl::PointXYZ>>>
        found;
    mps.segmentAndRefine(found);
    regions += found.size();
  }
  state.counters["planar_regions_per_keyframe"] = static_cast<double>(regions) / state.iterations();
  state.counters["points_per_keyframe"] = static_cast<double>(points) / state.iterations();
}

void BM_FlatlandFullUpdate(benchmark::State& state) {
  const auto& kfs = keyframes();
  PolygonMap map{config()};
  size_t i = 0;
  std::array<double, UpdateTimes{}.steps().size()> total_ms{};  // per step, summed
  for (auto _ : state) {
    const KeyframeData& kf = kfs[i % kfs.size()];
    const UpdateTimes t =
        map.integrate(Keyframe{i, kf.T_W_C, kf.cloud.points_C, kf.cloud.colors, kf.cloud.width})
            .times;
    const auto steps = t.steps();
    for (size_t k = 0; k < steps.size(); ++k) total_ms[k] += steps[k].second;
    ++i;
  }
  state.counters["map_polygons"] = static_cast<double>(map.polygonCount());
  // Each step's mean per keyframe.
  const auto names = UpdateTimes{}.steps();
  for (size_t k = 0; k < names.size(); ++k)
    state.counters[names[k].first] = total_ms[k] / static_cast<double>(state.iterations());
  // JFR 2009's steps, whose sum the 5 ms goal is for: all but decomposition and points.
  state.counters["paper_steps_ms"] = state.counters["local_model_ms"] + state.counters["merge_ms"] +
                                     state.counters["refine_ms"] + state.counters["labels_ms"];
}

// The loop world's map after 140 keyframes (every 6th frame), and the next 20 keyframes.
struct GrowingMap {
  PolygonMap map{config()};
  std::vector<sensors::PointCloud> clouds;
  std::vector<Pose> poses;
  std::vector<uint64_t> ids;
};
const GrowingMap& growingMap() {
  static const GrowingMap grown = [] {
    GrowingMap g;
    auto source = sensors::SyntheticSource::open(
        std::string(FLATLAND_SOURCE_DIR) + "/config/worlds/loop.yaml",
        sensors::SyntheticNoiseConfig{}, 0);
    FLATLAND_CHECK(source.ok(), source.status().toString());
    sensors::Frame frame;
    constexpr int64_t kStride = 6;
    for (int64_t k = 0; (*source)->next(frame).value() && k < 160 * kStride; k += kStride) {
      (*source)->seek(k + kStride);
      sensors::PointCloud cloud =
          stereo::depthToCloud(frame.depth, (*source)->info().camera, frame.color);
      const auto id = static_cast<uint64_t>(frame.index);
      if (k < 140 * kStride) {
        g.map.integrate(Keyframe{id, *frame.T_W_C_true, cloud.points_C, cloud.colors, cloud.width});
        continue;
      }
      g.clouds.push_back(std::move(cloud));
      g.poses.push_back(*frame.T_W_C_true);
      g.ids.push_back(id);
    }
    return g;
  }();
  return grown;
}

// The labels step of the next 20 updates (manual time: the step's own clock).
void BM_FlatlandLabelsGrowingMap(benchmark::State& state) {
  const GrowingMap& grown = growingMap();
  PolygonMap map = grown.map;
  size_t i = 0;
  for (auto _ : state) {
    const sensors::PointCloud& cloud = grown.clouds[i % grown.clouds.size()];
    const UpdateStats stats =
        map.integrate(Keyframe{grown.ids[i % grown.ids.size()], grown.poses[i % grown.poses.size()],
                               cloud.points_C, cloud.colors, cloud.width});
    state.SetIterationTime(stats.times.labels_ms / 1000);
    ++i;
  }
  state.counters["map_polygons"] = static_cast<double>(map.polygonCount());
}

// Labelling that whole map afresh, as an update would without the label graph.
void BM_FreshLabelsGrowingMap(benchmark::State& state) {
  const PolygonMap& map = growingMap().map;
  std::vector<CellKey> all;
  for (const auto& [key, cell] : map.cells()) all.push_back(key);
  for (auto _ : state) {
    LabelGraph graph{config()};
    benchmark::DoNotOptimize(graph.update(map.cells(), all).data());
  }
  state.counters["map_polygons"] = static_cast<double>(map.polygonCount());
}

BENCHMARK(BM_FlatlandDecomposition)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlatlandDecompositionGridOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PclTransformOctreeCells)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlatlandLocalModel)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PclPerCellRmsacHull)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PclOrganizedMultiPlane)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlatlandFullUpdate)->Unit(benchmark::kMillisecond)->Iterations(40);
BENCHMARK(BM_FlatlandLabelsGrowingMap)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20)
    ->UseManualTime();
BENCHMARK(BM_FreshLabelsGrowingMap)->Unit(benchmark::kMillisecond);

// Prints each benchmark's time and its ratio to the Flatland step it stands beside.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    // With --benchmark_repetitions the median stands for the run (it is reported after the
    // repetitions); the other aggregates are not times of a run.
    for (const auto& run : runs) {
      const bool aggregate = run.run_type == Run::RT_Aggregate;
      if (aggregate && run.aggregate_name != "median") continue;
      times_[run.run_name.function_name] = run.GetAdjustedRealTime();
      if (const auto it = run.counters.find("paper_steps_ms"); it != run.counters.end())
        paper_steps_ms_ = it->second.value;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const std::map<std::string, std::string> flatland_step = {
        {"BM_PclTransformOctreeCells", "BM_FlatlandDecompositionGridOnly"},
        {"BM_PclPerCellRmsacHull", "BM_FlatlandLocalModel"},
        {"BM_PclOrganizedMultiPlane", "BM_FlatlandDecomposition+BM_FlatlandLocalModel"},
        {"BM_FlatlandFullUpdate", "BM_FlatlandLocalModel"},
        {"BM_FreshLabelsGrowingMap", "BM_FlatlandLabelsGrowingMap"}};
    std::printf("\n| per keyframe | ms | ratio | to |\n|---|---|---|---|\n");
    for (const auto& [name, ms] : times_) {
      const auto step = flatland_step.find(name);
      const std::string& to = step == flatland_step.end() ? name : step->second;
      // "A+B": the sum of those steps' times.
      double to_ms = 0;
      bool measured = true;
      std::stringstream parts(to);
      for (std::string part; measured && std::getline(parts, part, '+');) {
        const auto it = times_.find(part);
        measured = it != times_.end();
        if (measured) to_ms += it->second;
      }
      if (!measured) continue;  // filtered out
      std::printf("| %s | %.2f | %.2f | %s |\n", name.c_str(), ms, ms / to_ms, to.c_str());
    }
    if (paper_steps_ms_ > 0) {
      std::printf(
          "the paper's steps (local model, merge, refinement, labels) of the full update: "
          "%.2f ms (goal: under 5)\n",
          paper_steps_ms_);
    }
    std::printf("(JFR 2009 reports about 250 ms per map update)\n");
  }

 private:
  std::map<std::string, double> times_;
  double paper_steps_ms_ = 0;  // the full update's, its median with repetitions
};

}  // namespace
}  // namespace flatland::mapping

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  flatland::mapping::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
