#pragma once
// Test helpers for the voxel map: analytic depth frames of a box room (ray-box intersection) and
// leaf-level comparison of OcTrees.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include <octomap/OcTree.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coseek/core/random.hpp"
#include "coseek/perception/rgbd_frame.hpp"

namespace coseek::test {

struct Box3 {
  Eigen::Vector3d min;
  Eigen::Vector3d max;
};

// A 6 m x 5 m room, 2.5 m high, with two desks (tops 0.69-0.72 m, legs), a shelf, a cabinet.
inline std::vector<Box3> synthetic_office() {
  std::vector<Box3> b;
  b.push_back({{-0.1, -0.1, -0.1}, {6.1, 5.1, 0.0}});  // floor
  b.push_back({{-0.1, -0.1, 0.0}, {0.0, 5.1, 2.5}});   // walls
  b.push_back({{6.0, -0.1, 0.0}, {6.1, 5.1, 2.5}});
  b.push_back({{-0.1, -0.1, 0.0}, {6.1, 0.0, 2.5}});
  b.push_back({{-0.1, 5.0, 0.0}, {6.1, 5.1, 2.5}});
  for (const Eigen::Vector2d& c : {Eigen::Vector2d(1.6, 1.35), Eigen::Vector2d(4.3, 3.6)}) {
    const Eigen::Vector2d h(0.6, 0.35);
    b.push_back({{c.x() - h.x(), c.y() - h.y(), 0.69}, {c.x() + h.x(), c.y() + h.y(), 0.72}});
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        const Eigen::Vector2d l(c.x() + sx * (h.x() - 0.05), c.y() + sy * (h.y() - 0.05));
        b.push_back({{l.x() - 0.025, l.y() - 0.025, 0.0}, {l.x() + 0.025, l.y() + 0.025, 0.69}});
      }
    }
  }
  b.push_back({{0.0, 3.8, 0.0}, {0.4, 4.9, 1.8}});  // shelf
  b.push_back({{5.2, 0.2, 0.0}, {5.9, 0.7, 1.1}});  // cabinet
  return b;
}

// The optical frame (z forward, x right, y down) of a camera at `position` looking along yaw
// (about +z) and tilt (positive up).
inline Eigen::Isometry3d look(const Eigen::Vector3d& position, double yaw_rad, double tilt_rad) {
  const Eigen::Vector3d f(std::cos(yaw_rad) * std::cos(tilt_rad),
                          std::sin(yaw_rad) * std::cos(tilt_rad), std::sin(tilt_rad));
  const Eigen::Vector3d r(std::sin(yaw_rad), -std::cos(yaw_rad), 0.0);
  const Eigen::Vector3d d = f.cross(r);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = r;
  t.linear().col(1) = d;
  t.linear().col(2) = f;
  t.translation() = position;
  return t;
}

// Renders depth (z along the optical axis; 0 where nothing within [min, max]) and a colour per
// box. Gaussian depth noise of `noise_m` from `seed`.
inline perception::RgbdFrame render_boxes(const std::vector<Box3>& boxes,
                                          const perception::CameraIntrinsics& k,
                                          const Eigen::Isometry3d& world_T_camera,
                                          double noise_m = 0.0, std::uint64_t seed = 1) {
  perception::RgbdFrame frame;
  frame.intrinsics = k;
  frame.world_T_camera = world_T_camera;
  const std::size_t n = static_cast<std::size_t>(k.width) * k.height;
  frame.depth_m.assign(n, 0.0f);
  frame.rgb.assign(3 * n, 0);
  coseek::Rng rng(coseek::derive_seed(seed, "synthetic-depth"));
  const Eigen::Vector3d o = world_T_camera.translation();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d d = world_T_camera.linear() * k.back_project(u, v, 1.0);
      double best = std::numeric_limits<double>::infinity();
      int best_box = -1;
      for (std::size_t bi = 0; bi < boxes.size(); ++bi) {
        double t0 = 0.0, t1 = best;
        bool hit = true;
        for (int a = 0; a < 3 && hit; ++a) {
          if (std::abs(d[a]) < 1e-12) {
            if (o[a] < boxes[bi].min[a] || o[a] > boxes[bi].max[a]) hit = false;
            continue;
          }
          double ta = (boxes[bi].min[a] - o[a]) / d[a], tb = (boxes[bi].max[a] - o[a]) / d[a];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
          if (t0 > t1) hit = false;
        }
        if (hit && t0 > 1e-6 && t0 < best) {
          best = t0;
          best_box = static_cast<int>(bi);
        }
      }
      const std::size_t i = frame.pixel(u, v);
      if (best_box < 0) continue;
      double z = best;  // the direction has unit optical z, so t is the depth
      if (noise_m > 0.0) z += noise_m * coseek::standard_normal(rng);
      if (z < k.min_depth_m || z > k.max_depth_m) continue;
      frame.depth_m[i] = static_cast<float>(z);
      frame.rgb[3 * i] = static_cast<std::uint8_t>(40 + 13 * best_box);
      frame.rgb[3 * i + 1] = static_cast<std::uint8_t>(200 - 7 * best_box);
      frame.rgb[3 * i + 2] = 120;
    }
  }
  return frame;
}

// A tour of camera poses around the synthetic office, at head height, looking at the desks.
inline std::vector<Eigen::Isometry3d> synthetic_tour(int count) {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < count; ++i) {
    const double s = static_cast<double>(i) / std::max(1, count);
    const Eigen::Vector3d p(1.0 + 4.0 * s, 2.5 + 0.8 * std::sin(6.0 * s), 1.0);
    const double yaw = -1.2 + 6.283185307179586 * s;
    const double tilt = -0.35 - 0.2 * std::cos(5.0 * s);
    poses.push_back(look(p, yaw, tilt));
  }
  return poses;
}

// Leaf values of a tree at full depth (pruned leaves expanded), keyed by packed key.
inline std::unordered_map<std::uint64_t, float> leaf_values(const octomap::OcTree& tree) {
  std::unordered_map<std::uint64_t, float> out;
  const double res = tree.getResolution();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const int span = 1 << (16 - static_cast<int>(it.getDepth()));
    const double half = 0.5 * it.getSize();
    const int k0 = tree.coordToKey(it.getX() - half + 0.5 * res);
    const int k1 = tree.coordToKey(it.getY() - half + 0.5 * res);
    const int k2 = tree.coordToKey(it.getZ() - half + 0.5 * res);
    for (int a = 0; a < span; ++a) {
      for (int b = 0; b < span; ++b) {
        for (int c = 0; c < span; ++c) {
          const std::uint64_t key = static_cast<std::uint64_t>(k0 + a) |
                                    (static_cast<std::uint64_t>(k1 + b) << 16) |
                                    (static_cast<std::uint64_t>(k2 + c) << 32);
          out[key] = it->getLogOdds();
        }
      }
    }
  }
  return out;
}

struct Agreement {
  double occupied = 0.0;  // Jaccard index of the occupied voxel sets
  double free = 0.0;      // Jaccard index of the free voxel sets
};

inline Agreement agreement(const octomap::OcTree& a, const octomap::OcTree& b) {
  const auto va = leaf_values(a), vb = leaf_values(b);
  const float thr = a.getOccupancyThresLog();
  std::size_t occ_a = 0, occ_b = 0, occ_both = 0, free_a = 0, free_b = 0, free_both = 0;
  for (const auto& [k, v] : va) {
    const bool occ = v > thr;
    (occ ? occ_a : free_a)++;
    const auto it = vb.find(k);
    if (it == vb.end()) continue;
    if (occ && it->second > thr) ++occ_both;
    if (!occ && !(it->second > thr)) ++free_both;
  }
  for (const auto& [k, v] : vb) (v > thr ? occ_b : free_b)++;
  auto jaccard = [](std::size_t x, std::size_t y, std::size_t both) {
    const std::size_t uni = x + y - both;
    return uni == 0 ? 1.0 : static_cast<double>(both) / static_cast<double>(uni);
  };
  return {jaccard(occ_a, occ_b, occ_both), jaccard(free_a, free_b, free_both)};
}

}  // namespace coseek::test
