#include "sensors/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

namespace flatland::sensors {
namespace {

constexpr double kNearClip_m = 0.01;
// Texture samples along the long side of an oblique pixel's footprint (anisotropic filtering);
// beyond this elongation each sample covers more than the short side.
constexpr int kMaxFootprintSamples = 4;
// Below this cosine of incidence the footprint stops growing along the slant.
constexpr double kMinIncidence = 0.03;

uint32_t hash3(int32_t x, int32_t y, uint32_t seed) {
  uint32_t h = seed ^ 0x9E3779B9u;
  h ^= static_cast<uint32_t>(x) * 0x85EBCA6Bu;
  h = (h << 13) | (h >> 19);
  h ^= static_cast<uint32_t>(y) * 0xC2B2AE35u;
  h *= 0x27D4EB2Du;
  h ^= h >> 15;
  return h;
}

double lattice(int32_t x, int32_t y, uint32_t seed) {
  return (hash3(x, y, seed) & 0xFFFFFF) / static_cast<double>(0xFFFFFF);
}

// The face (0..5 = -x, +x, -y, +y, -z, +z) of `box` on which the surface point `p_W` lies:
// the axis where the point is relatively closest to the box boundary.
int faceOf(const WorldBox& box, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d local = box.R_W_B.transpose() * (p_W - box.center_W);
  int face = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    const double gap = std::abs(box.half_extent_m[axis] - std::abs(local[axis]));
    if (gap < best) best = gap, face = 2 * axis + (local[axis] > 0 ? 1 : 0);
  }
  return face;
}

// Slab test of one image row against one box, in float and branch-free so that the compiler
// vectorises it: rays (d0 + i * step) for i in [0, n) from `origin_B` (box coordinates).
// Where the box is entered nearer than best_t, best_t and best_box are updated.
void intersectRow(const Eigen::Vector3f& origin_B, const Eigen::Vector3f& d0,
                  const Eigen::Vector3f& step, const Eigen::Vector3f& half, int n, int32_t box,
                  float* __restrict best_t, int32_t* __restrict best_box) {
  const float ox = origin_B.x(), oy = origin_B.y(), oz = origin_B.z();
  const float hx = half.x(), hy = half.y(), hz = half.z();
  for (int i = 0; i < n; ++i) {
    const float fi = static_cast<float>(i);
    const float ix = 1.0f / (d0.x() + fi * step.x());
    const float iy = 1.0f / (d0.y() + fi * step.y());
    const float iz = 1.0f / (d0.z() + fi * step.z());
    const float ax = (-hx - ox) * ix, bx = (hx - ox) * ix;
    const float ay = (-hy - oy) * iy, by = (hy - oy) * iy;
    const float az = (-hz - oz) * iz, bz = (hz - oz) * iz;
    const float nx = ax < bx ? ax : bx, fx = ax < bx ? bx : ax;
    const float ny = ay < by ? ay : by, fy = ay < by ? by : ay;
    const float nz = az < bz ? az : bz, fz = az < bz ? bz : az;
    float t_near = nx > ny ? nx : ny;
    t_near = t_near > nz ? t_near : nz;
    float t_far = fx < fy ? fx : fy;
    t_far = t_far < fz ? t_far : fz;
    const bool hit =
        (t_near <= t_far) & (t_near > static_cast<float>(kNearClip_m)) & (t_near < best_t[i]);
    best_t[i] = hit ? t_near : best_t[i];
    best_box[i] = hit ? box : best_box[i];
  }
}

// Pixel rectangle [x0, x1) x [y0, y1) that contains the box's projection.
void projectedBounds(const WorldBox& box, const PinholeCamera& camera, const Pose& T_C_W, int& x0,
                     int& x1, int& y0, int& y1) {
  double u_min = std::numeric_limits<double>::infinity(), u_max = -u_min;
  double v_min = u_min, v_max = -u_min;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d local((corner & 1 ? 1 : -1) * box.half_extent_m.x(),
                                (corner & 2 ? 1 : -1) * box.half_extent_m.y(),
                                (corner & 4 ? 1 : -1) * box.half_extent_m.z());
    const Eigen::Vector3d p_C = T_C_W * (box.center_W + box.R_W_B * local);
    if (p_C.z() < kNearClip_m) {  // a corner behind the camera: no finite bound
      x0 = 0, y0 = 0, x1 = camera.width, y1 = camera.height;
      return;
    }
    const Eigen::Vector2d uv = camera.project(p_C);
    u_min = std::min(u_min, uv.x()), u_max = std::max(u_max, uv.x());
    v_min = std::min(v_min, uv.y()), v_max = std::max(v_max, uv.y());
  }
  x0 = std::clamp(static_cast<int>(std::floor(u_min)), 0, camera.width);
  x1 = std::clamp(static_cast<int>(std::ceil(u_max)) + 1, 0, camera.width);
  y0 = std::clamp(static_cast<int>(std::floor(v_min)), 0, camera.height);
  y1 = std::clamp(static_cast<int>(std::ceil(v_max)) + 1, 0, camera.height);
}

}  // namespace

Renderer::Renderer(const SyntheticWorld& world, int threads)
    : world_(world), threads_(std::max(1, threads)) {
  textureLevels();  // build them now, not during the first frame
}

const std::vector<std::vector<uint8_t>>& Renderer::textureLevels() {
  // Four octaves of value noise, periodic over kTileUnits noise units, computed once: per
  // pixel the renderer then only interpolates (about ten times cheaper than evaluating it).
  static const std::vector<std::vector<uint8_t>> levels = [] {
    std::vector<std::vector<uint8_t>> out(1);
    std::vector<uint8_t>& texels = out[0];
    texels.resize(static_cast<size_t>(kTileTexels) * kTileTexels);
    const double per_unit = static_cast<double>(kTileTexels) / kTileUnits;
    auto periodic = [](double u, double v, double period, uint32_t seed) {
      // Value noise whose lattice wraps every `period` cells.
      const double fu = std::floor(u), fv = std::floor(v);
      const int32_t p = static_cast<int32_t>(period);
      const int32_t iu = static_cast<int32_t>(fu), iv = static_cast<int32_t>(fv);
      double tu = u - fu, tv = v - fv;
      tu = tu * tu * (3 - 2 * tu);
      tv = tv * tv * (3 - 2 * tv);
      auto at = [&](int32_t x, int32_t y) {
        return lattice(((x % p) + p) % p, ((y % p) + p) % p, seed);
      };
      const double a = at(iu, iv), b = at(iu + 1, iv), c = at(iu, iv + 1), d = at(iu + 1, iv + 1);
      return (a + (b - a) * tu) * (1 - tv) + (c + (d - c) * tu) * tv;
    };
    for (int y = 0; y < kTileTexels; ++y) {
      for (int x = 0; x < kTileTexels; ++x) {
        const double u = x / per_unit, v = y / per_unit;
        // Octave frequencies 1, 3 and 8 per unit keep the tile periodic.
        // The finest octave (about 6 mm at the default scale) gives corners up close.
        const double n = 0.4 * periodic(u, v, kTileUnits, 11) +
                         0.25 * periodic(3 * u, 3 * v, 3 * kTileUnits, 12) +
                         0.2 * periodic(8 * u, 8 * v, 8 * kTileUnits, 13) +
                         0.15 * periodic(24 * u, 24 * v, 24 * kTileUnits, 14);
        texels[static_cast<size_t>(y) * kTileTexels + x] =
            static_cast<uint8_t>(std::lround(255 * std::clamp(2.2 * (n - 0.5) + 0.5, 0.0, 1.0)));
      }
    }
    for (int size = kTileTexels / 2; size >= 1; size /= 2) {
      const std::vector<uint8_t>& fine = out.back();
      std::vector<uint8_t> coarse(static_cast<size_t>(size) * size);
      const size_t fine_size = static_cast<size_t>(size) * 2;
      for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
          const size_t i = 2 * static_cast<size_t>(y) * fine_size + 2 * static_cast<size_t>(x);
          coarse[static_cast<size_t>(y) * size + x] = static_cast<uint8_t>(
              (fine[i] + fine[i + 1] + fine[i + fine_size] + fine[i + fine_size + 1] + 2) / 4);
        }
      }
      out.push_back(std::move(coarse));
    }
    return out;
  }();
  return levels;
}

double Renderer::textureAt(int box_index, int face, const Eigen::Vector3d& p_W, double across_m,
                           const Eigen::Vector3d& along_W) const {
  const WorldBox& box = world_.boxes()[box_index];
  const Eigen::Vector3d local = box.R_W_B.transpose() * (p_W - box.center_W);
  // The two in-face axes, from the box corner, in metres: continuous across a face. Each face
  // starts at its own pseudo-random place in the tile.
  const int axis = face / 2, a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  const uint32_t seed = box.texture_seed * 6 + static_cast<uint32_t>(face);
  const double per_metre = kTileTexels / (kTileUnits * box.texture_scale_m);
  const double u =
      (local[a1] + box.half_extent_m[a1]) * per_metre + (hash3(1, 0, seed) % kTileTexels);
  const double v =
      (local[a2] + box.half_extent_m[a2]) * per_metre + (hash3(0, 1, seed) % kTileTexels);
  const Eigen::Vector3d along_B = box.R_W_B.transpose() * along_W;
  const double along_u = along_B[a1] * per_metre, along_v = along_B[a2] * per_metre;
  // Samples spread along the footprint's long side, each trilinear over its share of it.
  const double along_texels = std::sqrt(along_u * along_u + along_v * along_v);
  const double across_texels = across_m * per_metre;
  const int samples =
      std::clamp(static_cast<int>(std::ceil(along_texels / std::max(across_texels, 1.0))), 1,
                 kMaxFootprintSamples);
  const auto& levels = textureLevels();
  const double max_level = static_cast<double>(levels.size() - 1);
  const double level =
      std::clamp(std::log2(std::max({across_texels, along_texels / samples, 1.0})), 0.0, max_level);
  const int fine = static_cast<int>(level);
  const int coarse = std::min(fine + 1, static_cast<int>(max_level));
  const double blend = level - fine;
  auto bilinear = [&](int k, double uu, double vv) {
    const int size = kTileTexels >> k;
    const double scale = 1.0 / (1 << k);
    // Texel centres of level k sit at (i + 0.5) * 2^k - 0.5 in level-0 texels.
    const double uk = (uu + 0.5) * scale - 0.5, vk = (vv + 0.5) * scale - 0.5;
    const double fu = std::floor(uk), fv = std::floor(vk);
    const int x0 = static_cast<int>(fu) & (size - 1), y0 = static_cast<int>(fv) & (size - 1);
    const int x1 = (x0 + 1) & (size - 1), y1 = (y0 + 1) & (size - 1);
    const double tu = uk - fu, tv = vk - fv;
    const uint8_t* tile = levels[static_cast<size_t>(k)].data();
    auto texel = [&](int x, int y) {
      return static_cast<double>(tile[static_cast<size_t>(y) * size + x]);
    };
    const double top = texel(x0, y0) + (texel(x1, y0) - texel(x0, y0)) * tu;
    const double bottom = texel(x0, y1) + (texel(x1, y1) - texel(x0, y1)) * tu;
    return top + (bottom - top) * tv;
  };
  double sum = 0;
  for (int k = 0; k < samples; ++k) {
    const double offset = (k + 0.5) / samples - 0.5;
    const double uu = u + offset * along_u, vv = v + offset * along_v;
    const double at_fine = bilinear(fine, uu, vv);
    sum += blend > 0 ? at_fine + (bilinear(coarse, uu, vv) - at_fine) * blend : at_fine;
  }
  return sum / (255.0 * samples);
}

void Renderer::render(const PinholeCamera& camera, const Pose& T_W_C, RenderedView& out) const {
  const int w = camera.width, h = camera.height;
  if (out.depth.width() != w || out.depth.height() != h) {
    out.depth = DepthImage(w, h);
    out.surface_id = Image<uint16_t>(w, h);
    out.label = Image<Label>(w, h);
    out.gray = GrayImage(w, h);
    out.color = ColorImage(w, h);
  }
  if (threads_ == 1) return renderRows(camera, T_W_C, 0, h, out);
  std::vector<std::thread> workers;
  for (int t = 0; t < threads_; ++t) {
    workers.emplace_back(
        [&, t] { renderRows(camera, T_W_C, h * t / threads_, h * (t + 1) / threads_, out); });
  }
  for (auto& worker : workers) worker.join();
}

void Renderer::renderRows(const PinholeCamera& camera, const Pose& T_W_C, int row_begin,
                          int row_end, RenderedView& out) const {
  const int w = camera.width;
  const Pose T_C_W = T_W_C.inverse();
  const Eigen::Matrix3d R_W_C = T_W_C.rotationMatrix();
  const Eigen::Vector3d origin_W = T_W_C.translation();
  const size_t rows = static_cast<size_t>(row_end - row_begin);
  // t along rays whose camera-frame z is 1, so t is the depth itself.
  std::vector<float> t_best(rows * w, std::numeric_limits<float>::infinity());
  std::vector<int32_t> hit_box(rows * w, -1);

  const auto& boxes = world_.boxes();
  for (size_t b = 0; b < boxes.size(); ++b) {
    const WorldBox& box = boxes[b];
    int x0, x1, y0, y1;
    projectedBounds(box, camera, T_C_W, x0, x1, y0, y1);
    y0 = std::max(y0, row_begin);
    y1 = std::min(y1, row_end);
    const Eigen::Matrix3d R_B_C = box.R_W_B.transpose() * R_W_C;
    const Eigen::Vector3f origin_B =
        (box.R_W_B.transpose() * (origin_W - box.center_W)).cast<float>();
    // The ray of pixel (x, y) in box coordinates is linear in x: step along a row.
    const Eigen::Vector3f step_x = (R_B_C.col(0) / camera.fx).cast<float>();
    const Eigen::Vector3f half = box.half_extent_m.cast<float>();
    for (int y = y0; y < y1; ++y) {
      const Eigen::Vector3f d0 =
          (R_B_C * Eigen::Vector3d((x0 - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1))
              .cast<float>();
      const size_t i = static_cast<size_t>(y - row_begin) * w + x0;
      intersectRow(origin_B, d0, step_x, half, x1 - x0, static_cast<int32_t>(b), &t_best[i],
                   &hit_box[i]);
    }
  }

  for (int y = row_begin; y < row_end; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y - row_begin) * w + x;
      if (hit_box[i] < 0) {
        out.depth.at(x, y) = std::numeric_limits<float>::quiet_NaN();
        out.surface_id.at(x, y) = 0;
        out.label.at(x, y) = Label::kNone;
        out.gray.at(x, y) = 200;  // a bright, featureless sky
        out.color.at(x, y) = {200, 210, 225};
        continue;
      }
      const WorldBox& box = boxes[hit_box[i]];
      const Eigen::Vector3d ray_C((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1);
      const Eigen::Vector3d p_W = origin_W + R_W_C * ray_C * static_cast<double>(t_best[i]);
      const int face = faceOf(box, p_W);
      // A pixel sees range / fx across, and a surface seen obliquely 1 / incidence times that
      // along the slant: the texture is averaged over that footprint, as a pixel integrates
      // the light it receives (point samples alias into patterns that move unlike the surface).
      const Eigen::Vector3d ray_W = R_W_C * ray_C.normalized();
      const Eigen::Vector3d normal_W = box.R_W_B.col(face / 2);
      const double incidence = std::max(std::abs(normal_W.dot(ray_W)), kMinIncidence);
      const double across_m = ray_C.norm() * static_cast<double>(t_best[i]) / camera.fx;
      const Eigen::Vector3d slant_W = ray_W - normal_W.dot(ray_W) * normal_W;
      const double slant_norm = slant_W.norm();
      const Eigen::Vector3d along_W =
          slant_norm > 0 ? Eigen::Vector3d(slant_W * (across_m / incidence / slant_norm))
                         : Eigen::Vector3d::Zero();
      const double texture = textureAt(hit_box[i], face, p_W, across_m, along_W);
      const double shade = 0.35 + 0.65 * texture;
      out.depth.at(x, y) = t_best[i];
      out.surface_id.at(x, y) = static_cast<uint16_t>(box.first_surface_id + face);
      out.label.at(x, y) = box.face_labels[face];
      const Rgb8 c{static_cast<uint8_t>(box.color.r * shade),
                   static_cast<uint8_t>(box.color.g * shade),
                   static_cast<uint8_t>(box.color.b * shade)};
      out.color.at(x, y) = c;
      out.gray.at(x, y) =
          static_cast<uint8_t>(std::lround(0.299 * c.r + 0.587 * c.g + 0.114 * c.b));
    }
  }
}

}  // namespace flatland::sensors
