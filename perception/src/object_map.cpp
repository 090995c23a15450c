#include "coseek/perception/object_map.hpp"

#include <limits>

namespace coseek::perception {

ObjectMap::ObjectMap(const ObjectMapOptions& options) : options_(options) {}

void ObjectMap::add(const std::vector<Detection>& detections, double timestamp_s) {
  for (const Detection& d : detections) {
    if (d.kind != DetectionKind::kTarget || !d.world_point || !d.world_point->allFinite()) continue;
    const Eigen::Vector3d& p = *d.world_point;
    std::size_t best = objects_.size();
    double best_d2 = options_.merge_distance_m * options_.merge_distance_m;
    for (std::size_t i = 0; i < objects_.size(); ++i) {
      if (objects_[i].kind != d.kind) continue;
      const double d2 = (objects_[i].position_world - p).squaredNorm();
      if (d2 <= best_d2) {  // ties: strictly nearer wins, so the first-seen object keeps it
        if (best == objects_.size() || d2 < best_d2) best = i;
        best_d2 = d2;
      }
    }
    if (best == objects_.size()) {
      MappedObject o;
      o.kind = d.kind;
      o.position_world = p;
      o.observations = 1;
      o.first_seen_s = o.last_seen_s = timestamp_s;
      objects_.push_back(o);
      sums_.push_back(p);
      continue;
    }
    MappedObject& o = objects_[best];
    sums_[best] += p;
    ++o.observations;
    o.position_world = sums_[best] / static_cast<double>(o.observations);
    o.last_seen_s = timestamp_s;
  }
}

std::vector<int> assign_objects(const std::vector<MappedObject>& objects,
                                const std::vector<Desk>& desks,
                                const DeskAssignmentOptions& options) {
  std::vector<DeskSurface> surfaces;
  surfaces.reserve(desks.size());
  for (const Desk& d : desks) surfaces.push_back({d.id, d.polygon, d.top_height_m});
  std::vector<int> out;
  out.reserve(objects.size());
  for (const MappedObject& o : objects)
    out.push_back(assign_to_desk(o.position_world, surfaces, options).value_or(0));
  return out;
}

}  // namespace coseek::perception
