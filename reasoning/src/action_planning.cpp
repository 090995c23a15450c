#include "coseek/reasoning/action_planning.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "coseek/core/error.hpp"
#include "coseek/geometry/angles.hpp"
#include "coseek/geometry/grid_ray.hpp"
#include "coseek/geometry/travel_time_field.hpp"
#include "coseek/mapping/cell_occupancy.hpp"
#include "coseek/mapping/cell_state.hpp"
#include "coseek/mapping/voxel_map.hpp"

namespace coseek::reasoning {

using geometry::Cell;

const char* to_string(ActionKind k) {
  switch (k) {
    case ActionKind::kObjectExploration:
      return "object-exploration";
    case ActionKind::kFrontierExploration:
      return "frontier-exploration";
    case ActionKind::kNone:
      return "none";
  }
  return "?";
}

namespace {

// Desk cells that need no view (thesis 3.4 and 4.1.1): seen by the robot, searched by the person
// and, unless the option says otherwise, predicted for the person.
std::uint8_t covered_mask(const ActionPlanningOptions& o) {
  return mapping::kSeenByRobot | mapping::kSearchedByPerson |
         (o.leave_predicted_desks ? mapping::kPredictedForPerson : std::uint8_t{0});
}
constexpr std::uint8_t kPersonArea =
    mapping::kSearchedByPerson | mapping::kPredictedForPerson | mapping::kPersonPath;

// The caller's speed map is the one plan_action would build: same grid and speed options (its
// occupancy follows the label map's states by contract).
bool usable_speeds(const geometry::SpeedMap* speeds, const geometry::Grid2& g,
                   const geometry::SpeedOptions& so) {
  if (speeds == nullptr || !(speeds->grid() == g)) return false;
  const geometry::SpeedOptions& s = speeds->options();
  return s.nominal_speed_mps == so.nominal_speed_mps &&
         s.inflation_radius_m == so.inflation_radius_m && s.unknown_passable == so.unknown_passable;
}

// Unseen cells of each desk (desk id -> cells), ids ascending.
std::map<int, std::vector<Cell>> unseen_desk_cells(const mapping::LabelMap& map,
                                                   std::uint8_t covered) {
  std::map<int, std::vector<Cell>> out;
  const auto& ids = map.desk_ids();
  const auto& cov = map.coverage_layer();
  int last_id = 0;
  std::vector<Cell>* last = nullptr;  // the entry of last_id (a desk's cells come in runs)
  const std::size_t n = ids.size();
  for (std::size_t i = 0; i < n; ++i) {
    // Most cells are no desk's: four ids at a time through one 64-bit word while they are 0.
    for (std::uint64_t w = 0; i + 4 <= n; i += 4) {
      std::memcpy(&w, ids.data() + i, sizeof w);
      if (w != 0) break;
    }
    if (i >= n) break;
    if (ids[i] == 0) continue;
    if (ids[i] != last_id) {
      last_id = ids[i];
      last = &out[last_id];  // every detected desk gets an entry
    }
    if ((cov[i] & covered) == 0) last->push_back(map.grid().cell_at(i));
  }
  return out;
}

// Walls and unknown cells block the view; desk cells (below the camera) do not.
bool sees(const mapping::LabelMap& map, const Eigen::Vector2d& from, const Cell& target) {
  const auto& g = map.grid();
  const auto& ids = map.desk_ids();
  const auto& states = map.states();
  bool seen = true;
  geometry::walk_segment(g, from, g.center_of(target), [&](const Cell& c) {
    if (c == target) return false;  // seen
    if (!g.contains(c)) {
      seen = false;
      return false;
    }
    const std::size_t i = g.index(c);
    if (ids[i] != 0) return true;
    if (static_cast<mapping::CellState>(states[i]) != mapping::CellState::kFree) {
      seen = false;
      return false;
    }
    return true;
  });
  return seen;
}

// The voxel states (finest resolution) over a box, copied out of the OcTree once so that each
// view ray is a walk over an array. Voxel (i, j, k) is the cube [i, i+1) x [j, j+1) x [k, k+1)
// times the resolution, as OcTree keys are (key = floor(coordinate / resolution) + 2^15).
class VoxelSlab {
 public:
  VoxelSlab(const mapping::VoxelMap& voxels, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi)
      : res_(voxels.resolution_m()), inv_res_(1.0 / res_) {
    lo_ = index_of(lo);
    const Eigen::Vector3i top = index_of(hi);
    size_ = (top - lo_ + Eigen::Vector3i::Ones()).cwiseMax(0);
    state_.assign(static_cast<std::size_t>(size_.x()) * size_.y() * size_.z(),
                  static_cast<std::uint8_t>(mapping::VoxelState::kUnknown));
    const octomap::OcTree& tree = voxels.tree();
    if (tree.getRoot() == nullptr) return;
    const octomap::point3d bmin(static_cast<float>(lo_.x() * res_ + 0.5 * res_),
                                static_cast<float>(lo_.y() * res_ + 0.5 * res_),
                                static_cast<float>(lo_.z() * res_ + 0.5 * res_));
    const octomap::point3d bmax(static_cast<float>(top.x() * res_ + 0.5 * res_),
                                static_cast<float>(top.y() * res_ + 0.5 * res_),
                                static_cast<float>(top.z() * res_ + 0.5 * res_));
    for (auto it = tree.begin_leafs_bbx(bmin, bmax), end = tree.end_leafs_bbx(); it != end; ++it) {
      // A leaf covers span^3 finest voxels from its lowest corner.
      const int span = static_cast<int>(std::lround(it.getSize() * inv_res_));
      const double half = 0.5 * it.getSize();
      const Eigen::Vector3i c0 =
          index_of(Eigen::Vector3d(it.getX() - half + 0.5 * res_, it.getY() - half + 0.5 * res_,
                                   it.getZ() - half + 0.5 * res_));
      const auto st = static_cast<std::uint8_t>(
          tree.isNodeOccupied(*it) ? mapping::VoxelState::kOccupied : mapping::VoxelState::kFree);
      const Eigen::Vector3i a = (c0 - lo_).cwiseMax(0);
      const Eigen::Vector3i b = (c0 - lo_ + Eigen::Vector3i::Constant(span)).cwiseMin(size_);
      for (int k = a.z(); k < b.z(); ++k)
        for (int j = a.y(); j < b.y(); ++j)
          for (int i = a.x(); i < b.x(); ++i) state_[flat(i, j, k)] = st;
    }
  }

  // True when no voxel the segment a-b passes through (ends included) blocks: occupied ones, and
  // unknown ones when `unknown_blocks`. Voxels outside the box count as unknown. Amanatides-Woo
  // traversal; at an exact edge or corner crossing one of the touching voxels is visited.
  [[nodiscard]] bool clear(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           bool unknown_blocks) const {
    Eigen::Vector3i v = index_of(a);
    const Eigen::Vector3i last = index_of(b);
    const Eigen::Vector3d d = b - a;
    Eigen::Vector3i step;
    Eigen::Vector3d t_max, t_delta;
    for (int ax = 0; ax < 3; ++ax) {
      if (d[ax] > 0.0) {
        step[ax] = 1;
        t_max[ax] = ((v[ax] + 1) * res_ - a[ax]) / d[ax];
        t_delta[ax] = res_ / d[ax];
      } else if (d[ax] < 0.0) {
        step[ax] = -1;
        t_max[ax] = (v[ax] * res_ - a[ax]) / d[ax];
        t_delta[ax] = -res_ / d[ax];
      } else {
        step[ax] = 0;
        t_max[ax] = std::numeric_limits<double>::infinity();
        t_delta[ax] = std::numeric_limits<double>::infinity();
      }
    }
    const int max_steps = (last - v).cwiseAbs().sum();
    for (int n = 0;; ++n) {
      if (blocks(v, unknown_blocks)) return false;
      if (v == last || n >= max_steps) return true;
      int ax = 0;
      if (t_max[1] < t_max[ax]) ax = 1;
      if (t_max[2] < t_max[ax]) ax = 2;
      if (t_max[ax] > 1.0) return true;  // rounding: b's voxel is already behind
      v[ax] += step[ax];
      t_max[ax] += t_delta[ax];
    }
  }

 private:
  [[nodiscard]] Eigen::Vector3i index_of(const Eigen::Vector3d& p) const {
    return {static_cast<int>(std::floor(p.x() * inv_res_)),
            static_cast<int>(std::floor(p.y() * inv_res_)),
            static_cast<int>(std::floor(p.z() * inv_res_))};
  }
  [[nodiscard]] std::size_t flat(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * size_.y() + j) * size_.x() + i;
  }
  [[nodiscard]] bool blocks(const Eigen::Vector3i& v, bool unknown_blocks) const {
    const Eigen::Vector3i r = v - lo_;
    if ((r.array() < 0).any() || (r.array() >= size_.array()).any()) return unknown_blocks;
    const auto s = static_cast<mapping::VoxelState>(state_[flat(r.x(), r.y(), r.z())]);
    return s == mapping::VoxelState::kOccupied ||
           (unknown_blocks && s == mapping::VoxelState::kUnknown);
  }

  double res_;
  double inv_res_;
  Eigen::Vector3i lo_;
  Eigen::Vector3i size_;
  std::vector<std::uint8_t> state_;
};

// The end of a view ray in the voxel map: the clearance above the desk-top point, at least one
// voxel so that the ray ends in the layer above the desk's own top voxels.
double ray_end_height(const ActionPlanningOptions& o, double resolution_m) {
  return o.desk_height_m + std::max(o.voxel_clearance_m, resolution_m);
}

// Line of sight from a viewpoint to desk cells: the occupancy grid's cells, or with a voxel slab
// the 3D segment from the camera to the point above the desk top.
struct Sight {
  const mapping::LabelMap* map;
  const VoxelSlab* slab = nullptr;
  double end_z_m = 0.0;
  std::size_t* rays = nullptr;

  [[nodiscard]] bool operator()(const Eigen::Vector2d& p, const Cell& target,
                                const ActionPlanningOptions& o) const {
    if (rays != nullptr) ++*rays;
    if (slab == nullptr) return sees(*map, p, target);
    const Eigen::Vector2d q = map->grid().center_of(target);
    return slab->clear({p.x(), p.y(), o.camera_height_m}, {q.x(), q.y(), end_z_m},
                       o.unknown_voxels_block);
  }
};

// The box every view ray from candidates within `reach_m` of the cells' bounding box stays in.
std::unique_ptr<VoxelSlab> slab_for(const mapping::VoxelMap* voxels, const geometry::Grid2& g,
                                    const std::vector<Cell>& cells, double reach_m,
                                    const ActionPlanningOptions& o) {
  if (voxels == nullptr || cells.empty()) return nullptr;
  Eigen::Vector2d lo = g.center_of(cells.front());
  Eigen::Vector2d hi = lo;
  for (const Cell& c : cells) {
    lo = lo.cwiseMin(g.center_of(c));
    hi = hi.cwiseMax(g.center_of(c));
  }
  const double margin = reach_m + voxels->resolution_m();
  const double z_end = ray_end_height(o, voxels->resolution_m());
  const double z0 = std::min(o.camera_height_m, z_end) - voxels->resolution_m();
  const double z1 = std::max(o.camera_height_m, z_end) + voxels->resolution_m();
  return std::make_unique<VoxelSlab>(*voxels, Eigen::Vector3d(lo.x() - margin, lo.y() - margin, z0),
                                     Eigen::Vector3d(hi.x() + margin, hi.y() + margin, z1));
}

// hypot(d, dz) <= range_m, with hypot only near the boundary (d2 = d * d, squared in the caller).
bool in_view_range(double d2, double dz, double range_m, const Eigen::Vector2d& delta) {
  const double s2 = d2 + dz * dz, r2 = range_m * range_m;
  if (s2 < r2 * (1.0 - 1e-9)) return true;
  if (s2 > r2 * (1.0 + 1e-9)) return false;
  return std::hypot(delta.norm(), dz) <= range_m;
}

struct ViewedCell {
  double bearing_rad;
  double elevation_rad;
};

// The unseen cells in range and line of sight from a position, as directions.
std::vector<ViewedCell> in_sight(const mapping::LabelMap& map, const Eigen::Vector2d& p,
                                 const std::vector<Cell>& unseen, const Sight& sight,
                                 const ActionPlanningOptions& o) {
  std::vector<ViewedCell> out;
  const double dz = o.desk_height_m - o.camera_height_m;
  for (const Cell& c : unseen) {
    const Eigen::Vector2d q = map.grid().center_of(c);
    if (!in_view_range((q - p).squaredNorm(), dz, o.max_view_range_m, q - p)) continue;
    if (!sight(p, c, o)) continue;
    out.push_back({geometry::bearing(p, q), std::atan2(dz, (q - p).norm())});
  }
  return out;
}

std::size_t count_in_frustum(const std::vector<ViewedCell>& cells, double yaw, double tilt,
                             const ActionPlanningOptions& o) {
  std::size_t n = 0;
  for (const auto& c : cells) {
    if (std::abs(geometry::angle_difference(c.bearing_rad, yaw)) > 0.5 * o.horizontal_fov_rad) {
      continue;
    }
    if (std::abs(c.elevation_rad - tilt) > 0.5 * o.vertical_fov_rad) continue;
    ++n;
  }
  return n;
}

std::size_t in_range_count(const geometry::Grid2& g, const Eigen::Vector2d& p,
                           const std::vector<Cell>& unseen, const ActionPlanningOptions& o) {
  const double dz = o.desk_height_m - o.camera_height_m;
  std::size_t n = 0;
  for (const Cell& c : unseen) {
    const Eigen::Vector2d delta = g.center_of(c) - p;
    if (in_view_range(delta.squaredNorm(), dz, o.max_view_range_m, delta)) ++n;
  }
  return n;
}

// The view options the counts depend on.
bool same_view_options(const ActionPlanningOptions& a, const ActionPlanningOptions& b) {
  return a.candidate_spacing_m == b.candidate_spacing_m &&
         a.max_desk_distance_m == b.max_desk_distance_m && a.yaw_step_rad == b.yaw_step_rad &&
         a.tilts_rad == b.tilts_rad && a.horizontal_fov_rad == b.horizontal_fov_rad &&
         a.vertical_fov_rad == b.vertical_fov_rad && a.camera_height_m == b.camera_height_m &&
         a.desk_height_m == b.desk_height_m && a.max_view_range_m == b.max_view_range_m &&
         a.leave_predicted_desks == b.leave_predicted_desks;
}

}  // namespace

struct ViewpointCache::Impl {
  struct Desk {
    std::vector<Cell> unseen;
    Cell box_lo{}, box_hi{};  // the cells view rays can cross (inclusive)
    std::vector<std::uint8_t> states;
    std::vector<std::uint16_t> ids;
    // Per lattice position (iy * nx + ix): the count per (yaw, tilt) in scoring order; empty
    // while not scored.
    std::vector<std::vector<std::uint32_t>> counts;
  };
  geometry::Grid2 grid;
  ActionPlanningOptions options;
  std::map<int, Desk> desks;
  Stats stats;

  // The entry of a desk, reset unless its key is unchanged. lo / hi: the unseen cells' centre box.
  Desk& entry(const mapping::LabelMap& map, int desk_id, const std::vector<Cell>& unseen,
              const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, std::size_t positions) {
    const geometry::Grid2& g = map.grid();
    // Rays run from candidates within max_desk_distance_m of the box to cells in it; a cell
    // of margin covers the supercover's corner cells.
    const double m = options.max_desk_distance_m + g.resolution;
    const Cell a = g.cell_of(lo - Eigen::Vector2d::Constant(m));
    const Cell b = g.cell_of(hi + Eigen::Vector2d::Constant(m));
    const Cell c0{std::max(a.x - 1, 0), std::max(a.y - 1, 0)};
    const Cell c1{std::min(b.x + 1, g.width - 1), std::min(b.y + 1, g.height - 1)};
    std::vector<std::uint8_t> states;
    std::vector<std::uint16_t> ids;
    if (c0.x <= c1.x && c0.y <= c1.y) {
      const std::size_t w = static_cast<std::size_t>(c1.x - c0.x + 1);
      states.reserve(w * static_cast<std::size_t>(c1.y - c0.y + 1));
      ids.reserve(states.capacity());
      for (int y = c0.y; y <= c1.y; ++y) {
        const std::size_t i0 = g.index({c0.x, y});
        states.insert(states.end(), map.states().begin() + static_cast<std::ptrdiff_t>(i0),
                      map.states().begin() + static_cast<std::ptrdiff_t>(i0 + w));
        ids.insert(ids.end(), map.desk_ids().begin() + static_cast<std::ptrdiff_t>(i0),
                   map.desk_ids().begin() + static_cast<std::ptrdiff_t>(i0 + w));
      }
    }
    Desk& d = desks[desk_id];
    if (d.unseen == unseen && d.box_lo == c0 && d.box_hi == c1 && d.states == states &&
        d.ids == ids && d.counts.size() == positions) {
      return d;
    }
    d.unseen = unseen;
    d.box_lo = c0;
    d.box_hi = c1;
    d.states = std::move(states);
    d.ids = std::move(ids);
    d.counts.assign(positions, {});
    return d;
  }
};

ViewpointCache::ViewpointCache() : impl_(std::make_unique<Impl>()) {}
ViewpointCache::~ViewpointCache() = default;
ViewpointCache::ViewpointCache(ViewpointCache&&) noexcept = default;
ViewpointCache& ViewpointCache::operator=(ViewpointCache&&) noexcept = default;
const ViewpointCache::Stats& ViewpointCache::stats() const { return impl_->stats; }

std::size_t visible_unseen_cells(const mapping::LabelMap& map, const Eigen::Vector2d& position,
                                 double yaw_rad, double tilt_rad, int desk_id,
                                 const ActionPlanningOptions& options,
                                 const mapping::VoxelMap* voxels) {
  const auto unseen = unseen_desk_cells(map, covered_mask(options));
  auto it = unseen.find(desk_id);
  if (it == unseen.end() || it->second.empty()) return 0;
  std::vector<Cell> box = it->second;
  box.push_back(map.grid().cell_of(position));
  const auto slab = slab_for(voxels, map.grid(), box, 0.0, options);
  const Sight sight{&map, slab.get(),
                    voxels ? ray_end_height(options, voxels->resolution_m()) : 0.0, nullptr};
  return count_in_frustum(in_sight(map, position, it->second, sight, options), yaw_rad, tilt_rad,
                          options);
}

namespace {

// The robot's speed map on the inflated grid (a cell is passable when the footprint fits): the
// caller's when it is the one this would build, else one built into `own`.
const geometry::SpeedMap& robot_speeds(const PlanningInput& input, const ActionPlanningOptions& o,
                                       std::optional<geometry::SpeedMap>& own) {
  const geometry::Grid2& g = input.map->grid();
  geometry::SpeedOptions so;
  so.nominal_speed_mps = o.robot_speed_mps;
  so.inflation_radius_m = o.robot_radius_m;
  if (!usable_speeds(input.speeds, g, so))
    own.emplace(g, mapping::occupancy_of(input.map->states()), so);
  return own ? *own : *input.speeds;
}

// The robot's travel times from its position.
geometry::TravelTimeField robot_field(const geometry::SpeedMap& speeds,
                                      const Eigen::Vector2d& robot_m) {
  geometry::FieldSources src;
  src.points.push_back(robot_m);
  geometry::TravelTimeOptions to;
  to.crop_to_passable = true;  // solved once per decision, never updated
  return geometry::TravelTimeField(speeds, src, to);
}

// The viewpoint counts from earlier calls (grid occlusion only), emptied when the grid or the
// view options changed; null without a cache or with voxel occlusion.
ViewpointCache::Impl* prepared_cache(const PlanningInput& input, const ActionPlanningOptions& o) {
  if (input.viewpoint_cache == nullptr || input.voxels != nullptr) return nullptr;
  ViewpointCache::Impl* vc = &input.viewpoint_cache->impl();
  const geometry::Grid2& g = input.map->grid();
  if (!(vc->grid == g) || !same_view_options(vc->options, o)) {
    vc->desks.clear();
    vc->grid = g;
    vc->options = o;
  }
  return vc;
}

// What every stage of one decision reads.
struct PlanningContext {
  const PlanningInput& input;
  const ActionPlanningOptions& o;
  const mapping::LabelMap& map;
  const geometry::SpeedMap& speeds;
  const geometry::TravelTimeField& field;
  ViewpointCache::Impl* vc;  // null: no counts kept between calls
};

// Every desk's cells (seen ones too), as cell centres in row-major order, from one pass over the
// map: they measure a candidate's distance to the desk surface.
std::map<int, std::vector<Eigen::Vector2d>> desk_surfaces(const mapping::LabelMap& map) {
  std::map<int, std::vector<Eigen::Vector2d>> out;
  const geometry::Grid2& g = map.grid();
  const auto& ids = map.desk_ids();
  int last_id = 0;
  std::vector<Eigen::Vector2d>* last = nullptr;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] == 0) continue;
    if (ids[i] != last_id) {
      last_id = ids[i];
      last = &out[last_id];
    }
    last->push_back(g.center_of(g.cell_at(i)));
  }
  return out;
}

// The box of the cells' centres (`cells` not empty).
struct CentreBox {
  Eigen::Vector2d lo, hi;
};
CentreBox centre_box(const geometry::Grid2& g, const std::vector<Cell>& cells) {
  CentreBox b{g.center_of(cells.front()), g.center_of(cells.front())};
  for (const Cell& c : cells) {
    b.lo = b.lo.cwiseMin(g.center_of(c));
    b.hi = b.hi.cwiseMax(g.center_of(c));
  }
  return b;
}

// Viewpoint candidates (Miake et al., thesis 3.4): a lattice of candidate_spacing_m over the
// unseen cells' centre box grown by max_desk_distance_m; position (ix, iy) of nx x ny is
// lo + spacing x (ix, iy).
struct Lattice {
  Eigen::Vector2d lo;
  int nx, ny;
};
Lattice candidate_lattice(CentreBox box, const ActionPlanningOptions& o) {
  box.lo.array() -= o.max_desk_distance_m;
  box.hi.array() += o.max_desk_distance_m;
  const int nx =
      static_cast<int>(std::floor((box.hi.x() - box.lo.x()) / o.candidate_spacing_m)) + 1;
  const int ny =
      static_cast<int>(std::floor((box.hi.y() - box.lo.y()) / o.candidate_spacing_m)) + 1;
  return {box.lo, nx, ny};
}

// A candidate position worth scoring: its travel time and the gain's decay factor.
struct Admitted {
  double travel_time_s;
  double decay;
};

// thesis 3.4 (Miake et al.): a lattice position is a candidate between min_desk_distance_m and
// max_desk_distance_m of the desk surface; it is scored where the footprint fits, the robot can
// reach it and, with pruning, its bound (every unseen cell in range visible) beats `best_gain`
// (the exact body check, PlanningInput::footprint, only for candidates that pass the rest).
// Counts each outcome in `st`.
std::optional<Admitted> admit_candidate(const PlanningContext& ctx, const Eigen::Vector2d& p,
                                        const std::vector<Eigen::Vector2d>& surface,
                                        const std::vector<Cell>& cells, double best_gain,
                                        PlanningStats& st) {
  const ActionPlanningOptions& o = ctx.o;
  const geometry::Grid2& g = ctx.map.grid();
  // sqrt is monotone: the root of the least squared distance is the least distance.
  double dmin2 = std::numeric_limits<double>::infinity();
  for (const auto& q : surface) dmin2 = std::min(dmin2, (q - p).squaredNorm());
  const double dmin = std::sqrt(dmin2);
  if (dmin < o.min_desk_distance_m || dmin > o.max_desk_distance_m) return std::nullopt;
  ++st.candidate_positions;
  const auto cell = g.cell_in_grid(p);
  if (!cell || !ctx.speeds.passable(*cell)) {
    ++st.rejected_footprint;
    return std::nullopt;
  }
  const double t = ctx.field.time_at(p);
  if (!(t < geometry::kInfiniteTime)) {
    ++st.unreachable;
    return std::nullopt;
  }
  const double decay = std::exp(-o.travel_decay_per_s * t);
  // A candidate that cannot beat the best strictly could not replace it (ties keep the first),
  // so skipping never changes the choice.
  if (o.prune && static_cast<double>(in_range_count(g, p, cells, o)) * decay <= best_gain) {
    ++st.pruned;
    return std::nullopt;
  }
  // The exact body check last: it costs the most, and a candidate that is unreachable or cannot
  // beat the best is left whether the body fits there or not.
  if (ctx.input.footprint != nullptr && ctx.input.footprint->collides(p)) {
    ++st.rejected_footprint;
    return std::nullopt;
  }
  ++st.evaluated;
  return Admitted{t, decay};
}

// The viewed cells in the frustum of every head pose, in scoring order (yaw steps, then tilts).
void count_per_pose(const std::vector<ViewedCell>& viewed, int yaws, const ActionPlanningOptions& o,
                    std::vector<std::uint32_t>& counts) {
  counts.clear();
  for (int k = 0; k < yaws; ++k) {
    const double yaw = geometry::wrap_angle(k * o.yaw_step_rad);
    for (double tilt : o.tilts_rad) {
      counts.push_back(static_cast<std::uint32_t>(count_in_frustum(viewed, yaw, tilt, o)));
    }
  }
}

// Miake et al.: gain = visible unseen cells x decay; a pose replaces `best` only when its gain is
// strictly greater than `best_gain` (ties keep the first).
void take_best_pose(const std::vector<std::uint32_t>& counts, int yaws, const Eigen::Vector2d& p,
                    const Admitted& a, int desk_id, const ActionPlanningOptions& o,
                    PlannedAction& best, double& best_gain) {
  std::size_t pose_index = 0;
  for (int k = 0; k < yaws; ++k) {
    const double yaw = geometry::wrap_angle(k * o.yaw_step_rad);
    for (double tilt : o.tilts_rad) {
      const std::size_t n = counts[pose_index++];
      const double gain = static_cast<double>(n) * a.decay;
      if (gain > best_gain) {
        best_gain = gain;
        best.kind = ActionKind::kObjectExploration;
        best.position_m = p;
        best.yaw_rad = yaw;
        best.tilt_rad = tilt;
        best.target_id = desk_id;
        best.travel_time_s = a.travel_time_s;
        best.visible_cells = n;
        best.gain = gain;
      }
    }
  }
}

// Scores the candidate viewpoints of one desk with unseen `cells`, row by row of the lattice;
// the counts per pose come from the viewpoint cache where it kept them.
void explore_desk(const PlanningContext& ctx, int desk_id, const std::vector<Cell>& cells,
                  const std::vector<Eigen::Vector2d>& surface, PlannedAction& best,
                  double& best_gain) {
  const ActionPlanningOptions& o = ctx.o;
  PlanningStats& st = best.stats;
  const CentreBox box = centre_box(ctx.map.grid(), cells);
  // The voxel states around the desk, once for all its candidates.
  const mapping::VoxelMap* voxels = ctx.input.voxels;
  const auto slab = slab_for(voxels, ctx.map.grid(), cells, o.max_desk_distance_m, o);
  const Sight sight{&ctx.map, slab.get(), voxels ? ray_end_height(o, voxels->resolution_m()) : 0.0,
                    &st.rays_cast};
  const Lattice lattice = candidate_lattice(box, o);
  const int nx = lattice.nx, ny = lattice.ny;
  ViewpointCache::Impl* vc = ctx.vc;
  ViewpointCache::Impl::Desk* cached =
      vc != nullptr ? &vc->entry(ctx.map, desk_id, cells, box.lo, box.hi,
                                 static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny))
                    : nullptr;
  std::vector<std::uint32_t> local_counts;
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const Eigen::Vector2d p = lattice.lo + o.candidate_spacing_m * Eigen::Vector2d(ix, iy);
      const std::optional<Admitted> a = admit_candidate(ctx, p, surface, cells, best_gain, st);
      if (!a) continue;
      const int yaws = static_cast<int>(std::ceil(2.0 * geometry::kPi / o.yaw_step_rad - 1e-9));
      std::vector<std::uint32_t>& counts =
          cached != nullptr
              ? cached->counts[static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx) +
                               static_cast<std::size_t>(ix)]
              : local_counts;
      if (cached != nullptr && !counts.empty()) {
        ++vc->stats.reused;
      } else {
        if (vc != nullptr) ++vc->stats.scored;
        count_per_pose(in_sight(ctx.map, p, cells, sight, o), yaws, o, counts);
      }
      take_best_pose(counts, yaws, p, *a, desk_id, o, best, best_gain);
    }
  }
}

// thesis 3.4: Object Exploration while a detected desk has surface neither agent covered (nor,
// by default, predicted for the person: 4.1.1). True when a viewpoint sees some of it (`best`
// is then that viewpoint).
bool plan_object_exploration(const PlanningContext& ctx, PlannedAction& best) {
  const auto unseen = unseen_desk_cells(ctx.map, covered_mask(ctx.o));
  // desk id -> cell centres, built for the first desk with unseen cells.
  std::optional<std::map<int, std::vector<Eigen::Vector2d>>> surfaces;
  const std::vector<Eigen::Vector2d> no_surface;
  double best_gain = 0.0;
  for (const auto& [desk_id, cells] : unseen) {
    if (cells.empty()) continue;
    ++best.stats.desks_with_unseen_surface;
    if (!surfaces) surfaces = desk_surfaces(ctx.map);
    const auto sit = surfaces->find(desk_id);
    const std::vector<Eigen::Vector2d>& surface = sit != surfaces->end() ? sit->second : no_surface;
    explore_desk(ctx, desk_id, cells, surface, best, best_gain);
  }
  return best.kind == ActionKind::kObjectExploration;
}

Reason object_exploration_reason(const PlannedAction& best, const PlanningInput& input,
                                 const ActionPlanningOptions& o) {
  std::ostringstream d;
  d << "desk " << best.target_id << " has surface neither the robot saw nor the person "
    << "searched; the viewpoint sees " << best.visible_cells << " of its unseen cells after "
    << best.travel_time_s << " s (occlusion by the "
    << (input.voxels ? "voxel map" : "occupancy grid") << ")";
  return {"object-exploration", "3.4", d.str(), {}, best.gain, o.travel_decay_per_s};
}

// thesis 3.4: a cell is in the person's area when a cell flagged searched / predicted / person
// path lies within the radius. The disk of offsets is symmetric, so that is looked up around the
// frontier cells only (the same cells as growing every flagged cell by the disk).
class PersonArea {
 public:
  PersonArea(const mapping::LabelMap& map, double radius_m)
      : g_(map.grid()), cov_(map.coverage_layer()) {
    const int r = static_cast<int>(std::ceil(radius_m / g_.resolution));
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if (std::hypot(dx, dy) * g_.resolution <= radius_m) disk_.push_back({dx, dy});
      }
    }
  }
  [[nodiscard]] bool contains(const Cell& c) const {
    for (const Cell& d : disk_) {
      const Cell n{c.x + d.x, c.y + d.y};
      if (g_.contains(n) && (cov_[g_.index(n)] & kPersonArea) != 0) return true;
    }
    return false;
  }

 private:
  const geometry::Grid2& g_;
  const std::vector<std::uint8_t>& cov_;
  std::vector<Cell> disk_;  // offsets within the radius
};

// A frontier's reachable cell of least travel time where the footprint fits (the first on ties);
// the time is kInfiniteTime when there is none.
std::pair<double, Cell> nearest_reachable_cell(const PlanningContext& ctx,
                                               const mapping::Frontier& f) {
  const geometry::Grid2& g = ctx.map.grid();
  const geometry::BodyCheck* footprint = ctx.input.footprint;
  double tf = geometry::kInfiniteTime;
  Cell at{};
  if (footprint == nullptr) {
    for (const Cell& c : f.cells) {
      const double tc = ctx.field.time_at(c);
      if (tc < tf) {
        tf = tc;
        at = c;
      }
    }
    return {tf, at};
  }
  // The body check only in order of (time, position in the frontier) until one fits: the same
  // cell as checking every cell, with usually one check.
  std::vector<std::pair<double, std::size_t>> order;
  order.reserve(f.cells.size());
  for (std::size_t k = 0; k < f.cells.size(); ++k) {
    const double tc = ctx.field.time_at(f.cells[k]);
    if (tc < geometry::kInfiniteTime) order.emplace_back(tc, k);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [tc, k] : order) {
    if (!footprint->collides(g.center_of(f.cells[k]))) return {tc, f.cells[k]};
  }
  return {tf, at};
}

// thesis 3.4: Frontier Exploration, the nearest reachable frontier outside the person's area
// (`best` when there is one). Returns the indices of the frontiers looked at.
std::vector<std::size_t> plan_frontier_exploration(const PlanningContext& ctx,
                                                   PlannedAction& best) {
  const ActionPlanningOptions& o = ctx.o;
  const geometry::Grid2& g = ctx.map.grid();
  const std::vector<mapping::Frontier>& frontiers = ctx.input.frontiers;
  PlanningStats& st = best.stats;
  const PersonArea person_area(ctx.map, o.person_area_radius_m);
  std::vector<std::size_t> looked;
  double best_t = geometry::kInfiniteTime;
  for (std::size_t k = 0; k < frontiers.size(); ++k) {
    const auto& f = frontiers[k];
    if (f.cells.empty()) continue;
    std::size_t inside = 0;
    for (const Cell& c : f.cells) inside += g.contains(c) && person_area.contains(c) ? 1 : 0;
    if (static_cast<double>(inside) >= o.person_area_fraction * f.cells.size()) {
      ++st.frontiers_excluded;
      continue;
    }
    looked.push_back(k);
    const auto [tf, at] = nearest_reachable_cell(ctx, f);
    if (!(tf < geometry::kInfiniteTime)) {
      ++st.frontiers_unreachable;
      continue;
    }
    if (tf < best_t) {
      best_t = tf;
      best.kind = ActionKind::kFrontierExploration;
      best.position_m = g.center_of(at);
      best.yaw_rad = geometry::bearing(ctx.input.robot_m, f.centroid_world);
      best.tilt_rad = 0.0;
      best.target_id = f.id;
      best.travel_time_s = tf;
      best.gain = 0.0;
    }
  }
  return looked;
}

Reason frontier_reason(const PlannedAction& best, std::vector<std::size_t> looked,
                       const ActionPlanningOptions& o) {
  const PlanningStats& st = best.stats;
  std::ostringstream d;
  if (best.kind == ActionKind::kFrontierExploration) {
    d << (st.desks_with_unseen_surface == 0
              ? "no detected desk has uncovered surface"
              : "no reachable viewpoint sees the uncovered desk surface")
      << "; frontier " << best.target_id << " is the nearest reachable one outside the person's "
      << "area (" << st.frontiers_excluded << " excluded)";
    return {"frontier-exploration", "3.4", d.str(), std::move(looked), best.travel_time_s,
            o.person_area_fraction};
  }
  d << "no uncovered desk surface in view and no reachable frontier outside the person's area ("
    << st.frontiers_excluded << " excluded, " << st.frontiers_unreachable << " unreachable)";
  return {"nothing-to-do", "3.4", d.str(), std::move(looked), std::nullopt, o.person_area_fraction};
}

}  // namespace

// thesis 3.4: Object Exploration when a viewpoint sees uncovered desk surface, else Frontier
// Exploration (or nothing to do).
PlannedAction plan_action(const PlanningInput& input, const ActionPlanningOptions& o) {
  if (input.map == nullptr) throw Error("plan_action: no label map");
  if (!(o.candidate_spacing_m > 0.0) || !(o.yaw_step_rad > 0.0) || !(o.robot_speed_mps > 0.0)) {
    throw Error("plan_action: spacing, yaw step and speed must be positive");
  }
  std::optional<geometry::SpeedMap> own_speeds;
  const geometry::SpeedMap& speeds = robot_speeds(input, o, own_speeds);
  const geometry::TravelTimeField field = robot_field(speeds, input.robot_m);
  const PlanningContext ctx{input, o, *input.map, speeds, field, prepared_cache(input, o)};
  PlannedAction best;
  if (plan_object_exploration(ctx, best)) {
    best.reason = object_exploration_reason(best, input, o);
    return best;
  }
  std::vector<std::size_t> looked = plan_frontier_exploration(ctx, best);
  best.reason = frontier_reason(best, std::move(looked), o);
  return best;
}

void record_reached(RobotSearchHistory& history, const PlannedAction& action) {
  // thesis 4.4.1: every reached viewpoint is recorded as a desk or a frontier viewpoint.
  if (action.kind == ActionKind::kNone) return;
  history.viewpoints.push_back({action.position_m,
                                action.kind == ActionKind::kObjectExploration
                                    ? geometry::ViewpointKind::kDesk
                                    : geometry::ViewpointKind::kFrontier,
                                action.target_id});
}

}  // namespace coseek::reasoning
