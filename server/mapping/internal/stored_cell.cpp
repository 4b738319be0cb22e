#include "mapping/internal/stored_cell.h"

#include <boost/crc.hpp>

namespace flatland::mapping::internal {

uint32_t crc32(std::string_view bytes) {
  boost::crc_32_type crc;
  crc.process_bytes(bytes.data(), bytes.size());
  return crc.checksum();
}

void encodeCell(const CellKey& key, const MapCell& cell, v1::StoredCell& stored) {
  v1::StoredCell* c = &stored;
  c->set_x(key.x);
  c->set_y(key.y);
  c->set_z(key.z);
  c->set_version(cell.version);
  for (const MapPolygon& p : cell.polygons) {
    v1::StoredPolygon* sp = c->add_polygons();
    sp->set_id(p.id);
    const Eigen::Vector3d& n = p.polygon.plane().normal();
    sp->set_normal_x(n.x());
    sp->set_normal_y(n.y());
    sp->set_normal_z(n.z());
    sp->set_offset(p.polygon.plane().offset());
    for (const auto& v : p.polygon.vertices3d()) {
      sp->add_vertices(v.x());
      sp->add_vertices(v.y());
      sp->add_vertices(v.z());
    }
    sp->set_support(p.support);
    sp->set_label(static_cast<v1::Label>(p.label));
    sp->set_version(p.version);
    sp->set_keyframe_id(p.keyframe_id);
  }
  for (const Surfel& s : cell.surfels) {
    for (int k = 0; k < 3; ++k) {
      c->add_surfel_positions(s.position_W[k]);
      c->add_surfel_normals(s.normal_W[k]);
      c->add_surfel_colors(s.color[k]);
    }
    c->add_surfel_counts(s.count);
    c->add_surfel_subcells(s.subcell);
    c->add_surfel_keyframe_ids(s.keyframe_id);
  }
}

StatusOr<MapCell> decodeCell(const v1::StoredCell& c, const std::string& path) {
  MapCell cell;
  cell.version = c.version();
  for (const v1::StoredPolygon& sp : c.polygons()) {
    const Eigen::Vector3d n(sp.normal_x(), sp.normal_y(), sp.normal_z());
    if (!(n.norm() > 0.5) || !n.allFinite() || sp.vertices_size() % 3 != 0 ||
        !v1::Label_IsValid(sp.label())) {
      return dataLoss(path + ": polygon " + std::to_string(sp.id()) + " is malformed");
    }
    std::vector<Eigen::Vector3d> vertices;
    for (int i = 0; i + 2 < sp.vertices_size(); i += 3) {
      vertices.emplace_back(sp.vertices(i), sp.vertices(i + 1), sp.vertices(i + 2));
    }
    auto polygon = ConvexPolygon::fromPoints(Plane(n, sp.offset()), vertices);
    if (!polygon.ok())
      return dataLoss(path + ": polygon " + std::to_string(sp.id()) + ": " +
                      polygon.status().message());
    cell.polygons.push_back({sp.id(), std::move(polygon).value(), sp.support(),
                             static_cast<Label>(sp.label()), sp.version(), sp.keyframe_id()});
  }
  const int surfels = c.surfel_counts_size();
  if (c.surfel_positions_size() != 3 * surfels || c.surfel_normals_size() != 3 * surfels ||
      c.surfel_colors_size() != 3 * surfels || c.surfel_subcells_size() != surfels ||
      (c.surfel_keyframe_ids_size() != 0 && c.surfel_keyframe_ids_size() != surfels)) {
    return dataLoss(path + ": cell (" + std::to_string(c.x()) + ", " + std::to_string(c.y()) +
                    ", " + std::to_string(c.z()) + ") has inconsistent surfel lists");
  }
  for (int i = 0; i < surfels; ++i) {
    Surfel s;
    s.position_W = {c.surfel_positions(3 * i), c.surfel_positions(3 * i + 1),
                    c.surfel_positions(3 * i + 2)};
    s.normal_W = {c.surfel_normals(3 * i), c.surfel_normals(3 * i + 1),
                  c.surfel_normals(3 * i + 2)};
    s.color = {c.surfel_colors(3 * i), c.surfel_colors(3 * i + 1), c.surfel_colors(3 * i + 2)};
    s.count = c.surfel_counts(i);
    s.subcell = static_cast<uint8_t>(c.surfel_subcells(i));
    if (c.surfel_keyframe_ids_size() != 0) s.keyframe_id = c.surfel_keyframe_ids(i);
    cell.surfels.push_back(s);
  }
  return cell;
}

}  // namespace flatland::mapping::internal
