// Map update per 640x480 keyframe on synthetic:two_level (stereo noise, true poses), side by
// side with the obvious PCL implementations of the same local model:
//  - Flatland: decomposition into cells, local model (per-cell RMSAC + hull) and the full
//    update (merge, refinement, labels, points);
//  - PCL per cell: pcl::RandomizedMEstimatorSampleConsensus + pcl::ProjectInliers +
//    pcl::ConvexHull on the same cells;
//  - PCL organized multi-plane segmentation (integral-image normals +
//    pcl::OrganizedMultiPlaneSegmentation) on the whole organized cloud.
#include <benchmark/benchmark.h>
#include <pcl/console/print.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/filters/project_inliers.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/rmsac.h>
#include <pcl/sample_consensus/sac_model_plane.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>
#include <pcl/surface/convex_hull.h>

#include <cstdio>
#include <map>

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

// The keyframe's points transformed, subsampled and grouped by cell, as the full update does.
void BM_FlatlandDecomposition(benchmark::State& state) {
  const auto& kfs = keyframes();
  size_t i = 0, points = 0;
  for (auto _ : state) {
    const KeyframeData& kf = kfs[i % kfs.size()];
    const CellDecomposition d = decomposeKeyframe(
        Keyframe{i, kf.T_W_C, kf.cloud.points_C, kf.cloud.colors, kf.cloud.width}, config());
    points += d.points_W.size();
    ++i;
  }
  state.counters["points_per_keyframe"] = static_cast<double>(points) / state.iterations();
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

void BM_PclOrganizedMultiPlane(benchmark::State& state) {
  const auto& kfs = keyframes();
  size_t i = 0, regions = 0;
  for (auto _ : state) {
    const sensors::PointCloud& c = kfs[i++ % kfs.size()].cloud;
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>(c.width, c.height);
    for (size_t k = 0; k < c.points_C.size(); ++k) {
      (*cloud)[k] = {c.points_C[k].x(), c.points_C[k].y(), c.points_C[k].z()};
    }
    cloud->is_dense = false;
    pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
    ne.setMaxDepthChangeFactor(0.02f);
    ne.setNormalSmoothingSize(10.0f);
    ne.setInputCloud(cloud);
    auto normals = std::make_shared<pcl::PointCloud<pcl::Normal>>();
    ne.compute(*normals);
    pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
    mps.setMinInliers(200);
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
}

void BM_FlatlandFullUpdate(benchmark::State& state) {
  const auto& kfs = keyframes();
  PolygonMap map{config()};
  size_t i = 0;
  for (auto _ : state) {
    const KeyframeData& kf = kfs[i % kfs.size()];
    map.integrate(Keyframe{i, kf.T_W_C, kf.cloud.points_C, kf.cloud.colors, kf.cloud.width});
    ++i;
  }
  state.counters["map_polygons"] = static_cast<double>(map.polygonCount());
}

BENCHMARK(BM_FlatlandDecomposition)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlatlandLocalModel)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PclPerCellRmsacHull)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PclOrganizedMultiPlane)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlatlandFullUpdate)->Unit(benchmark::kMillisecond)->Iterations(40);

// Prints each benchmark's time and its ratio to the Flatland local model.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    // With --benchmark_repetitions the median stands for the run (it is reported after the
    // repetitions); the other aggregates are not times of a run.
    for (const auto& run : runs) {
      const bool aggregate = run.run_type == Run::RT_Aggregate;
      if (aggregate && run.aggregate_name != "median") continue;
      times_[run.run_name.str()] = run.GetAdjustedRealTime();
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const double ours = times_["BM_FlatlandLocalModel"];
    std::printf("\n| per keyframe | ms | ratio to Flatland local model |\n|---|---|---|\n");
    for (const auto& [name, ms] : times_)
      std::printf("| %s | %.2f | %.2f |\n", name.c_str(), ms, ms / ours);
    std::printf("(JFR 2009 reports about 250 ms per map update)\n");
  }

 private:
  std::map<std::string, double> times_;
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
