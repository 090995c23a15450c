// Desk detection and tracking on synthetic voxel maps: voxels are set directly in an OcTree and
// the slice is updated from the resulting state changes, so the truth of every desk is exact.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <octomap/OcTree.h>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/mapping/height_slice.hpp"
#include "coseek/mapping/label_map.hpp"
#include "coseek/perception/desk_detector.hpp"

namespace coseek::perception {
namespace {

using geometry::Cell;
using geometry::Grid2;
using mapping::VoxelChange;
using mapping::VoxelState;

constexpr double kRes = 0.05;

// A rectangle in the plane: centre, size along its own axes, yaw.
struct Footprint {
  Eigen::Vector2d center{0.0, 0.0};
  Eigen::Vector2d size{1.2, 0.7};
  double yaw_rad = 0.0;

  [[nodiscard]] Eigen::Vector2d local(const Eigen::Vector2d& p) const {
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    const Eigen::Vector2d d = p - center;
    return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
  }
  [[nodiscard]] bool contains(const Eigen::Vector2d& p, double margin = 0.0) const {
    const Eigen::Vector2d l = local(p);
    return std::abs(l.x()) <= 0.5 * size.x() + margin && std::abs(l.y()) <= 0.5 * size.y() + margin;
  }
  [[nodiscard]] std::vector<Eigen::Vector2d> corners() const {
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    std::vector<Eigen::Vector2d> out;
    for (const auto& [u, v] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      const double x = 0.5 * size.x() * u, y = 0.5 * size.y() * v;
      out.emplace_back(center.x() + c * x - s * y, center.y() + s * x + c * y);
    }
    return out;
  }
};

// An OcTree written voxel by voxel, with the height slice following it.
class World {
 public:
  explicit World(const Grid2& grid) : tree_(kRes), slice_(grid, kRes) {}

  void set(const octomap::OcTreeKey& key, VoxelState s) {
    const VoxelState before = mapping::classify(tree_, tree_.search(key));
    if (before == s || s == VoxelState::kUnknown) return;
    tree_.setNodeValue(key, s == VoxelState::kOccupied ? 2.0f : -2.0f);
    pending_.push_back({key, before, s});
  }
  // Every voxel whose centre lies in the footprint (grown by margin_m) and in [z0, z1].
  template <typename Pred>
  void fill(const Footprint& f, double margin_m, double z0, double z1, VoxelState s, Pred keep) {
    Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
    for (const auto& c : f.corners()) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    lo.array() -= margin_m + kRes;
    hi.array() += margin_m + kRes;
    for (double x = lo.x(); x <= hi.x(); x += kRes) {
      for (double y = lo.y(); y <= hi.y(); y += kRes) {
        for (double z = z0; z <= z1 + 1e-9; z += kRes) {
          const octomap::OcTreeKey key = tree_.coordToKey(x, y, z);
          const octomap::point3d p = tree_.keyToCoord(key);
          const Eigen::Vector2d q(p.x(), p.y());
          if (p.z() < z0 - 1e-6 || p.z() > z1 + 1e-6) continue;
          if (f.contains(q, margin_m) && keep(q)) set(key, s);
        }
      }
    }
  }
  void fill(const Footprint& f, double margin_m, double z0, double z1, VoxelState s) {
    fill(f, margin_m, z0, z1, s, [](const Eigen::Vector2d&) { return true; });
  }

  // A desk: the top voxel layer (the one containing the surface), legs at the corners down to the
  // floor; optionally the free space below the top and around the desk seen.
  void desk(const Footprint& f, double top_m, bool seen_below = true, bool seen_around = true) {
    const double top_centre = tree_.keyToCoord(tree_.coordToKey(top_m - 1e-3));
    fill(f, 0.0, top_centre, top_centre, VoxelState::kOccupied);
    const auto corners = f.corners();
    auto is_leg = [&](const Eigen::Vector2d& p) {
      const Eigen::Vector2d l = f.local(p);
      return std::abs(l.x()) > 0.5 * f.size.x() - 0.06 && std::abs(l.y()) > 0.5 * f.size.y() - 0.06;
    };
    fill(f, 0.0, 0.025, top_centre - kRes, VoxelState::kOccupied, is_leg);
    if (seen_below) {
      fill(f, 0.0, 0.075, top_centre - kRes, VoxelState::kFree,
           [&](const Eigen::Vector2d& p) { return !is_leg(p); });
    }
    if (seen_around) {
      fill(f, 0.15, 0.075, 0.525, VoxelState::kFree,
           [&](const Eigen::Vector2d& p) { return !f.contains(p); });
    }
  }

  const std::vector<VoxelChange>& commit() {
    last_ = std::move(pending_);
    pending_.clear();
    slice_.update(last_);
    return last_;
  }

  [[nodiscard]] const octomap::OcTree& tree() const { return tree_; }
  [[nodiscard]] const mapping::HeightSlice& slice() const { return slice_; }
  [[nodiscard]] octomap::OcTree& tree() { return tree_; }

 private:
  octomap::OcTree tree_;
  mapping::HeightSlice slice_;
  std::vector<VoxelChange> pending_, last_;
};

Grid2 room() { return Grid2::covering({0.0, 0.0}, {8.0, 6.0}, kRes); }

bool inside(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    if ((poly[i].y() > p.y()) != (poly[j].y() > p.y()) &&
        p.x() < (poly[j].x() - poly[i].x()) * (p.y() - poly[i].y()) / (poly[j].y() - poly[i].y()) +
                    poly[i].x()) {
      in = !in;
    }
  }
  return in;
}

double sampled_iou(const std::vector<Eigen::Vector2d>& a, const Footprint& truth) {
  const double r = 0.5 * truth.size.norm() + 0.3;
  int both = 0, either = 0;
  for (double x = truth.center.x() - r; x <= truth.center.x() + r; x += 0.005) {
    for (double y = truth.center.y() - r; y <= truth.center.y() + r; y += 0.005) {
      const Eigen::Vector2d p(x, y);
      const bool in_a = inside(a, p), in_b = truth.contains(p);
      both += in_a && in_b;
      either += in_a || in_b;
    }
  }
  return either > 0 ? static_cast<double>(both) / either : 0.0;
}

double polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * a;
}

// Each truth corner has a polygon vertex within one cell (diagonal) and vice versa.
void expect_polygon_near(const std::vector<Eigen::Vector2d>& poly, const Footprint& truth) {
  const double tol = kRes * std::sqrt(2.0) + 1e-9;
  ASSERT_EQ(poly.size(), 4u);
  EXPECT_GT(polygon_area(poly), 0.0) << "counter-clockwise";
  for (const auto& c : truth.corners()) {
    double best = 1e9;
    for (const auto& v : poly) best = std::min(best, (v - c).norm());
    EXPECT_LE(best, tol) << "corner " << c.transpose();
  }
  for (const auto& v : poly) {
    double best = 1e9;
    for (const auto& c : truth.corners()) best = std::min(best, (v - c).norm());
    EXPECT_LE(best, tol) << "vertex " << v.transpose();
  }
}

TEST(DeskDetector, FindsAxisAlignedAndRotatedDesksOfDifferentSizes) {
  World w(room());
  const std::vector<std::pair<Footprint, double>> truth = {
      {{{1.5, 1.5}, {1.2, 0.7}, 0.0}, 0.72}, {{{4.0, 1.5}, {1.6, 0.8}, 0.0}, 0.90 - 0.02},
      {{{1.8, 4.0}, {1.4, 0.7}, 0.5}, 0.74}, {{{5.5, 4.2}, {2.0, 1.0}, -1.1}, 0.70},
      {{{6.8, 1.6}, {0.8, 0.6}, 0.3}, 0.62},
  };
  for (const auto& [f, h] : truth) w.desk(f, h);
  w.commit();
  const std::vector<Desk> desks = detect_desks(w.slice(), w.tree());
  ASSERT_EQ(desks.size(), truth.size());
  for (const auto& [f, h] : truth) {
    const Desk* found = nullptr;
    for (const Desk& d : desks) {
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      for (const auto& v : d.polygon) c += v / static_cast<double>(d.polygon.size());
      if ((c - f.center).norm() < 0.1) found = &d;
    }
    ASSERT_NE(found, nullptr) << f.center.transpose();
    SCOPED_TRACE(testing::Message() << "desk at " << f.center.transpose());
    if (std::abs(f.yaw_rad) < 1e-9) {
      // Grid-aligned edges: the region is exactly the top.
      expect_polygon_near(found->polygon, f);
      EXPECT_NEAR(found->area_m2, f.size.prod(), 1e-9);
      // Through the cell centres: half a cell inside the top's edges.
      EXPECT_GT(sampled_iou(found->polygon, f), 0.88);
    } else {
      expect_polygon_near(found->polygon, f);
      EXPECT_GT(sampled_iou(found->polygon, f), f.size.minCoeff() < 0.7 ? 0.8 : 0.85);
      // The staircase of cells differs from the rectangle by at most half a cell along its edges.
      EXPECT_NEAR(found->area_m2, f.size.prod(), 0.5 * kRes * 2.0 * f.size.sum());
    }
    EXPECT_NEAR(found->top_height_m, h, 0.5 * kRes + 1e-9);
    EXPECT_GT(found->confidence, 0.7);
    EXPECT_LE(found->confidence, 1.0);
  }
  // Ids 1..n, sorted.
  for (std::size_t i = 0; i < desks.size(); ++i) EXPECT_EQ(desks[i].id, static_cast<int>(i) + 1);
}

TEST(DeskDetector, RejectsCabinetsButKeepsTheDeskWithLegsBesideThem) {
  World w(room());
  const Footprint desk{{2.0, 2.0}, {1.2, 0.7}, 0.0};
  w.desk(desk, 0.72);
  // A solid cabinet 0.8 m high right beside the desk (0.1 m gap, closed by the closing).
  const Footprint cabinet{{3.1, 2.0}, {0.8, 0.6}, 0.0};
  w.fill(cabinet, 0.0, 0.025, 0.775, VoxelState::kOccupied);
  // A sideboard seen from the front: its top and its front face down to the floor, the floor in
  // front of it free; the inside and the other sides never seen.
  const Footprint sideboard{{5.5, 2.0}, {1.6, 0.5}, 0.0};
  w.fill(sideboard, 0.0, 0.725, 0.725, VoxelState::kOccupied);
  const Footprint front{{5.5, 1.775}, {1.6, 0.05}, 0.0};
  w.fill(front, 0.0, 0.025, 0.675, VoxelState::kOccupied);
  const Footprint before_front{{5.5, 1.6}, {1.6, 0.3}, 0.0};
  w.fill(before_front, 0.0, 0.075, 0.525, VoxelState::kFree);
  // A shelf: faces all the way up seen from two sides.
  const Footprint shelf_front{{2.0, 5.0}, {2.0, 0.1}, 0.0};
  w.fill(shelf_front, 0.0, 0.025, 1.775, VoxelState::kOccupied);
  w.commit();
  // The slice sees all four.
  for (const auto& p : {desk.center, cabinet.center, sideboard.center, shelf_front.center}) {
    EXPECT_TRUE(w.slice().occupied(w.slice().grid().cell_of(p))) << p.transpose();
  }
  const std::vector<Desk> desks = detect_desks(w.slice(), w.tree());
  ASSERT_EQ(desks.size(), 1u);
  expect_polygon_near(desks[0].polygon, desk);
  EXPECT_NEAR(desks[0].top_height_m, 0.72, 0.5 * kRes);
}

TEST(DeskDetector, UnseenSpaceBelowIsNoEvidenceOfACabinet) {
  World w(room());
  const Footprint f{{3.0, 3.0}, {1.2, 0.7}, 0.0};
  // Seen from above only: nothing known below the top.
  const double top_centre = w.tree().keyToCoord(w.tree().coordToKey(0.72 - 1e-3));
  w.fill(f, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  w.commit();
  const std::vector<Desk> desks = detect_desks(w.slice(), w.tree());
  ASSERT_EQ(desks.size(), 1u);
  EXPECT_NEAR(desks[0].confidence, 1.0, 1e-9);
}

TEST(DeskDetector, RejectsRegionsBelowTheMinimumArea) {
  World w(room());
  w.desk({{1.5, 1.5}, {0.5, 0.5}, 0.0}, 0.72);  // 0.25 m^2
  w.desk({{4.0, 1.5}, {0.6, 0.6}, 0.0}, 0.72);  // 0.36 m^2 (minus the four leg cells: 0.35)
  w.desk({{4.0, 4.0}, {1.0, 0.4}, 0.0}, 0.72);  // 0.40 m^2
  w.commit();
  const std::vector<Desk> desks = detect_desks(w.slice(), w.tree());
  ASSERT_EQ(desks.size(), 2u);
  for (const Desk& d : desks) EXPECT_GE(d.area_m2, 0.3);
  DeskDetectorOptions strict;
  strict.min_area_m2 = 0.37;
  EXPECT_EQ(detect_desks(w.slice(), w.tree(), strict).size(), 1u);
}

TEST(DeskDetector, ClosingFillsSmallHolesInTheTop) {
  World w(room());
  const Footprint f{{3.0, 3.0}, {1.2, 0.7}, 0.0};
  // The top with two single unseen cells inside.
  const double top_centre = w.tree().keyToCoord(w.tree().coordToKey(0.72 - 1e-3));
  w.fill(f, 0.0, top_centre, top_centre, VoxelState::kOccupied, [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d l = f.local(p);
    return !(std::abs(l.x() - 0.225) < 0.01 && std::abs(l.y() - 0.025) < 0.01) &&
           !(std::abs(l.x() + 0.275) < 0.01 && std::abs(l.y() - 0.125) < 0.01);
  });
  w.commit();
  const std::vector<Desk> desks = detect_desks(w.slice(), w.tree());
  ASSERT_EQ(desks.size(), 1u);
  EXPECT_NEAR(desks[0].area_m2, 1.2 * 0.7, 1e-9);  // the closed region
  expect_polygon_near(desks[0].polygon, f);
}

TEST(DeskTracking, ADeskSeenInHalvesKeepsOneIdAfterTheHalvesJoin) {
  World w(room());
  DeskTracker tracker;
  const Footprint desk{{3.0, 3.0}, {1.6, 0.8}, 0.0};
  const double top_centre = w.tree().keyToCoord(w.tree().coordToKey(0.72 - 1e-3));
  auto part = [&](double lx0, double lx1) {
    w.fill(desk, 0.0, top_centre, top_centre, VoxelState::kOccupied, [&](const Eigen::Vector2d& p) {
      const double lx = desk.local(p).x();
      return lx >= lx0 && lx <= lx1;
    });
  };
  tracker.update(w.slice(), w.tree(), w.commit());  // empty map
  EXPECT_TRUE(tracker.desks().empty());
  part(-0.8, -0.2);  // left 0.6 m
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 1u);
  const int left = tracker.desks()[0].id;
  part(0.25, 0.8);  // right 0.55 m, a 0.45 m unseen gap between
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 2u);
  const int right = tracker.desks()[0].id == left ? tracker.desks()[1].id : tracker.desks()[0].id;
  EXPECT_NE(left, right);
  EXPECT_TRUE(tracker.merges().empty());
  part(-0.8, 0.8);  // the middle seen
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 1u);
  EXPECT_EQ(tracker.desks()[0].id, std::min(left, right));
  expect_polygon_near(tracker.desks()[0].polygon, desk);
  ASSERT_EQ(tracker.merges().size(), 1u);
  EXPECT_EQ(tracker.merges()[0].from_id, std::max(left, right));
  EXPECT_EQ(tracker.merges()[0].into_id, std::min(left, right));
  EXPECT_EQ(tracker.merges()[0].update, 3u);
  // The id stays while more of the map comes in.
  w.desk(desk, 0.72);
  w.desk({{6.0, 3.0}, {1.2, 0.7}, 0.0}, 0.72);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 2u);
  EXPECT_EQ(tracker.desks()[0].id, std::min(left, right));
  EXPECT_EQ(tracker.desks()[1].id, std::max(left, right) + 1);
}

TEST(DeskTracking, AGrowingDeskKeepsItsId) {
  World w(room());
  DeskTracker tracker;
  const Footprint desk{{3.0, 3.0}, {1.4, 0.8}, 0.4};
  const double top_centre = w.tree().keyToCoord(w.tree().coordToKey(0.74 - 1e-3));
  int id = 0;
  double last_area = 0.0;
  for (int step = 1; step <= 6; ++step) {
    const double reach = -0.7 + 1.4 * step / 6.0;
    w.fill(desk, 0.0, top_centre, top_centre, VoxelState::kOccupied,
           [&](const Eigen::Vector2d& p) { return desk.local(p).x() <= reach; });
    tracker.update(w.slice(), w.tree(), w.commit());
    if (step == 1) {
      EXPECT_TRUE(tracker.desks().empty()) << "below the minimum area";
      continue;
    }
    ASSERT_EQ(tracker.desks().size(), 1u) << step;
    if (id == 0) id = tracker.desks()[0].id;
    EXPECT_EQ(tracker.desks()[0].id, id) << step;
    EXPECT_GT(tracker.desks()[0].area_m2, last_area);
    last_area = tracker.desks()[0].area_m2;
  }
  expect_polygon_near(tracker.desks()[0].polygon, desk);
  EXPECT_TRUE(tracker.merges().empty());
}

// Two desks a few cells apart, the second seen later: noisy voxels in the gap join them for one
// update (the second id merges into the first), then the gap is seen free again and they part. Each
// desk keeps the id it had before the join (the sequence of a desk id switch in the office tour).
TEST(DeskTracking, TwoDesksJoinedForAnUpdateGetTheirIdsBackWhenTheyPart) {
  World w(room());
  DeskTracker tracker;
  const Footprint big{{3.0, 3.0}, {1.2, 0.7}, 0.0};
  const Footprint small{{4.05, 3.0}, {0.6, 0.7}, 0.0};  // 0.15 m gap between x 3.6 and 3.75
  const Footprint bridge{{3.675, 3.0}, {0.3, 0.05}, 0.0};
  const double top_centre = w.tree().keyToCoord(w.tree().coordToKey(0.72 - 1e-3));
  auto id_at = [&](const Eigen::Vector2d& p) {
    const Grid2& g = tracker.grid();
    return static_cast<int>(tracker.desk_id_layer()[g.index(g.cell_of(p))]);
  };
  w.fill(big, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 1u);
  w.fill(small, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 2u);
  const int big_id = id_at(big.center), small_id = id_at(small.center);
  ASSERT_NE(big_id, 0);
  ASSERT_NE(small_id, 0);
  ASSERT_NE(big_id, small_id);
  // Noise bridges the gap: one region, the later id merged into the earlier.
  w.fill(bridge, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 1u);
  EXPECT_EQ(id_at(small.center), big_id);
  ASSERT_EQ(tracker.merges().size(), 1u);
  EXPECT_EQ(tracker.merges()[0].from_id, small_id);
  // The gap seen free again: two desks with their former ids, the merge undone.
  w.fill(bridge, 0.0, top_centre, top_centre, VoxelState::kFree);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 2u);
  EXPECT_EQ(id_at(big.center), big_id);
  EXPECT_EQ(id_at(small.center), small_id);
  EXPECT_TRUE(tracker.merges().empty());
  // A further desk elsewhere gets a fresh id.
  w.desk({{6.0, 1.5}, {1.2, 0.7}, 0.0}, 0.72);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 3u);
  EXPECT_EQ(id_at({6.0, 1.5}), std::max(big_id, small_id) + 1);
}

// A desk seen first grows, through noise in the gap, into a neighbour never seen on its own: one
// region, one id. When the gap is seen free the region splits; the neighbour's part is the larger,
// yet the id stays with the desk where it was first seen and the neighbour gets a new id (the
// sequence of a desk id switch in the open-plan tour).
TEST(DeskTracking, ADeskWhoseRegionSplitsKeepsItsIdWhereItWasFirstSeen) {
  World w(room());
  DeskTracker tracker;
  const Footprint first{{4.0, 3.0}, {0.8, 0.7}, 0.0};
  const Footprint neighbour{{2.95, 3.0}, {1.1, 0.7}, 0.0};  // 0.2 m gap between x 3.5 and 3.6
  const Footprint bridge{{3.55, 3.0}, {0.3, 0.1}, 0.0};
  const double top_centre = w.tree().keyToCoord(w.tree().coordToKey(0.72 - 1e-3));
  auto id_at = [&](const Eigen::Vector2d& p) {
    const Grid2& g = tracker.grid();
    return static_cast<int>(tracker.desk_id_layer()[g.index(g.cell_of(p))]);
  };
  w.fill(first, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 1u);
  const int first_id = id_at(first.center);
  ASSERT_NE(first_id, 0);
  // The neighbour comes into view already joined to the first desk.
  w.fill(bridge, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  w.fill(neighbour, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 1u);
  EXPECT_EQ(id_at(neighbour.center), first_id);
  EXPECT_EQ(id_at(first.center), first_id);
  // The gap seen free: two desks, the first keeps its id, the neighbour's is new.
  w.fill(bridge, 0.0, top_centre, top_centre, VoxelState::kFree);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 2u);
  EXPECT_EQ(id_at(first.center), first_id);
  const int neighbour_id = id_at(neighbour.center);
  EXPECT_NE(neighbour_id, 0);
  EXPECT_NE(neighbour_id, first_id);
  EXPECT_TRUE(tracker.merges().empty());
  // Both stay on later updates; a full recomputation keeps them too.
  w.desk(first, 0.72);
  w.desk(neighbour, 0.72);
  tracker.update(w.slice(), w.tree(), w.commit());
  EXPECT_EQ(id_at(first.center), first_id);
  EXPECT_EQ(id_at(neighbour.center), neighbour_id);
  tracker.recompute(w.slice(), w.tree());
  EXPECT_EQ(id_at(first.center), first_id);
  EXPECT_EQ(id_at(neighbour.center), neighbour_id);
}

// A desk that is not detected for some updates (its top seen free, as when noise or an occluder
// takes it out of the slice) and then seen again in the same place comes back with its id.
TEST(DeskTracking, ADeskMissedForSomeUpdatesComesBackWithItsId) {
  World w(room());
  DeskTracker tracker;
  const Footprint a{{2.0, 2.0}, {1.2, 0.7}, 0.0}, b{{5.5, 4.0}, {1.0, 0.8}, 0.3};
  const double top_centre = w.tree().keyToCoord(w.tree().coordToKey(0.72 - 1e-3));
  w.fill(a, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 1u);
  const int a_id = tracker.desks()[0].id;
  w.fill(a, 0.0, top_centre, top_centre, VoxelState::kFree);
  w.fill(b, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 1u);
  const int b_id = tracker.desks()[0].id;
  EXPECT_NE(b_id, a_id);
  tracker.update(w.slice(), w.tree(), w.commit());  // nothing new
  EXPECT_EQ(tracker.desks().size(), 1u);
  // Seen again, first only in part (a 0.7 m piece), then whole.
  w.fill(a, 0.0, top_centre, top_centre, VoxelState::kOccupied,
         [&](const Eigen::Vector2d& p) { return a.local(p).x() < 0.1; });
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 2u);
  EXPECT_EQ(tracker.desks()[0].id, a_id);
  w.fill(a, 0.0, top_centre, top_centre, VoxelState::kOccupied);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 2u);
  EXPECT_EQ(tracker.desks()[0].id, a_id);
  EXPECT_EQ(tracker.desks()[1].id, b_id);
  expect_polygon_near(tracker.desks()[0].polygon, a);
  EXPECT_TRUE(tracker.merges().empty());
}

TEST(DeskTracking, WritesIdsIntoTheLabelMap) {
  World w(room());
  DeskTracker tracker;
  const Footprint a{{2.0, 2.0}, {1.2, 0.7}, 0.0}, b{{5.0, 4.0}, {1.0, 0.8}, 0.6};
  w.desk(a, 0.72);
  w.desk(b, 0.72);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 2u);
  // A LabelMap on another grid (coarser, shifted).
  mapping::LabelMap labels(Grid2{-0.03, 0.02, 0.1, 82, 60});
  labels.set_desk_id({0, 0}, 9);  // stale: cleared
  tracker.write_to(labels);
  const Grid2& g = labels.grid();
  int marked = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Cell c = g.cell_at(i);
    const Eigen::Vector2d p = g.center_of(c);
    const int id = labels.desk_id(c);
    marked += id != 0;
    // Well inside a desk: its id; well outside all: none.
    if (a.contains(p, -0.1)) {
      EXPECT_EQ(id, tracker.desks()[0].id);
    }
    if (b.contains(p, -0.1)) {
      EXPECT_EQ(id, tracker.desks()[1].id);
    }
    if (!a.contains(p, 0.1) && !b.contains(p, 0.1)) {
      EXPECT_EQ(id, 0) << p.transpose();
    }
    // Exactly the cells whose centre lies inside a desk polygon.
    const int expected = inside(tracker.desks()[0].polygon, p)   ? tracker.desks()[0].id
                         : inside(tracker.desks()[1].polygon, p) ? tracker.desks()[1].id
                                                                 : 0;
    EXPECT_EQ(id, expected) << p.transpose();
  }
  EXPECT_GT(marked, 100);
  // The tracker's own layer: the region cells.
  const auto& layer = tracker.desk_id_layer();
  const Grid2& sg = tracker.grid();
  EXPECT_EQ(layer[sg.index(sg.cell_of(a.center))], tracker.desks()[0].id);
  EXPECT_EQ(layer[sg.index(sg.cell_of({0.5, 0.5}))], 0);
}

// Random sequences of map updates: desks appearing piecewise, cabinets, chairs, clutter, voxels
// cleared again. After each, the incremental tracker equals one that recomputes everything.
TEST(DeskTracking, IncrementalUpdateEqualsFullRecomputation) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    coseek::Rng rng(coseek::derive_seed(seed, "desk-incremental-test"));
    auto u = [&](double a, double b) { return a + (b - a) * coseek::uniform01(rng); };
    World w(room());
    DeskTracker incremental, full;
    std::size_t with_desks = 0, merged = 0;
    for (int step = 0; step < 30; ++step) {
      const double kind = coseek::uniform01(rng);
      const Footprint f{{u(0.5, 7.5), u(0.5, 5.5)}, {u(0.3, 1.8), u(0.3, 1.0)}, u(-1.6, 1.6)};
      if (kind < 0.35) {
        w.desk(f, u(0.6, 0.85), coseek::uniform01(rng) < 0.5, coseek::uniform01(rng) < 0.7);
      } else if (kind < 0.55) {
        // Part of a desk top only (grows and joins over the steps).
        const double cut = u(-0.5, 0.5);
        w.fill(f, 0.0, 0.725, 0.725, VoxelState::kOccupied,
               [&](const Eigen::Vector2d& p) { return f.local(p).x() < cut * f.size.x(); });
      } else if (kind < 0.7) {
        w.fill(f, 0.0, 0.025, u(0.6, 1.9), VoxelState::kOccupied);  // cabinet
      } else if (kind < 0.85) {
        w.fill(f, 0.0, 0.075, 0.975, VoxelState::kFree);  // carving (voxels seen free again)
      } else {
        for (int k = 0; k < 40; ++k) {  // clutter
          w.set(w.tree().coordToKey(u(0, 8), u(0, 6), u(0, 1.2)),
                coseek::uniform01(rng) < 0.6 ? VoxelState::kOccupied : VoxelState::kFree);
        }
      }
      const std::vector<VoxelChange>& changes = w.commit();
      const std::vector<Desk> a = incremental.update(w.slice(), w.tree(), changes);
      const std::vector<Desk> b = full.recompute(w.slice(), w.tree());
      ASSERT_EQ(a.size(), b.size()) << "step " << step;
      for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i], b[i]) << "step " << step << " desk " << a[i].id;
      }
      ASSERT_EQ(incremental.merges().size(), full.merges().size());
      for (std::size_t i = 0; i < incremental.merges().size(); ++i) {
        EXPECT_EQ(incremental.merges()[i].from_id, full.merges()[i].from_id);
        EXPECT_EQ(incremental.merges()[i].into_id, full.merges()[i].into_id);
      }
      ASSERT_EQ(incremental.desk_id_layer(), full.desk_id_layer()) << "step " << step;
      if (step > 0) {
        EXPECT_FALSE(incremental.last_update().full);
      }
      with_desks += !a.empty();
      merged = incremental.merges().size();
    }
    EXPECT_GT(with_desks, 10u);
    (void)merged;
  }
}

TEST(DeskTracking, IncrementalUpdateTouchesOnlyTheChangedNeighbourhood) {
  World w(room());
  DeskTracker tracker;
  w.desk({{1.5, 1.5}, {1.2, 0.7}, 0.0}, 0.72);
  w.desk({{5.5, 4.5}, {1.2, 0.7}, 0.0}, 0.72);
  tracker.update(w.slice(), w.tree(), w.commit());
  ASSERT_EQ(tracker.desks().size(), 2u);
  const std::vector<Desk> before = tracker.desks();
  // A small change near the first desk only.
  w.fill({{1.5, 1.5}, {0.2, 0.2}, 0.0}, 0.0, 0.875, 0.875, VoxelState::kOccupied);
  tracker.update(w.slice(), w.tree(), w.commit());
  EXPECT_FALSE(tracker.last_update().full);
  EXPECT_EQ(tracker.last_update().regions_examined, 1u);
  ASSERT_EQ(tracker.desks().size(), 2u);
  EXPECT_EQ(tracker.desks()[1], before[1]);
  // Median of the cells' highest layer: unchanged by a small object on the top.
  EXPECT_EQ(tracker.desks()[0].top_height_m, before[0].top_height_m);
}

TEST(DeskDetector, RejectsBadOptions) {
  DeskDetectorOptions o;
  o.min_area_m2 = -1.0;
  EXPECT_THROW(DeskTracker{o}, coseek::Error);
  o = {};
  o.column_min_z_m = 0.6;
  o.column_max_z_m = 0.5;
  EXPECT_THROW(DeskTracker{o}, coseek::Error);
}

}  // namespace
}  // namespace coseek::perception
