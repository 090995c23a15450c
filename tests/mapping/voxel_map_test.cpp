#include "coseek/mapping/voxel_map.hpp"

#include <gtest/gtest.h>

#include <iostream>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <tuple>

#include "coseek/core/error.hpp"
#include "coseek/perception/depth_to_cloud.hpp"
#include "mapping/voxel_synthetic.hpp"

namespace coseek::mapping {
namespace {

namespace fs = std::filesystem;

octomap::Pointcloud to_octomap(const std::vector<Eigen::Vector3f>& points) {
  octomap::Pointcloud pc;
  for (const auto& p : points) pc.push_back(p.x(), p.y(), p.z());
  return pc;
}

octomap::point3d to_point3d(const Eigen::Vector3d& p) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
}

struct Frame {
  std::vector<Eigen::Vector3f> points;
  Eigen::Vector3d origin;
};

std::vector<Frame> tour_frames(int count, int width, int height, double noise_m) {
  const auto boxes = test::synthetic_office();
  auto k = perception::CameraIntrinsics::from_fov(width, height, 58.0, 45.0);
  std::vector<Frame> frames;
  int i = 0;
  for (const auto& pose : test::synthetic_tour(count)) {
    const auto frame = test::render_boxes(boxes, k, pose, noise_m, static_cast<std::uint64_t>(++i));
    frames.push_back({perception::depth_to_world_cloud(frame).points, pose.translation()});
  }
  return frames;
}

fs::path scratch_dir(const std::string& name) {
  const char* root = std::getenv("COSEEK_TEST_TMP");
  fs::path dir = fs::path(root != nullptr ? root : fs::temp_directory_path().string()) / name;
  fs::create_directories(dir);
  return dir;
}

TEST(VoxelMap, PerPointCastingEqualsInsertPointCloudExactly) {
  VoxelMapOptions options;
  options.ray_casting = RayCasting::kPerPoint;
  VoxelMap ours(options);
  octomap::OcTree plain(options.resolution_m);
  for (const Frame& f : tour_frames(4, 160, 120, 0.004)) {
    ours.integrate(f.points, f.origin);
    plain.insertPointCloud(to_octomap(f.points), to_point3d(f.origin), options.max_range_m);
  }
  const auto a = test::leaf_values(ours.tree());
  const auto b = test::leaf_values(plain);
  ASSERT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);
}

TEST(VoxelMap, PerPointCastingEqualsPlainOnVoxelBordersAndAtTheRangeLimit) {
  // Points exactly on voxel borders (float multiples of the resolution, both signs, and one ulp
  // either side), at exactly max range and just beyond it, in counts that are not multiples of
  // four: the endpoint tests (vectorised where the CPU has AVX2) must give the keys and range
  // decisions of OcTree::computeUpdate.
  VoxelMapOptions options;
  options.ray_casting = RayCasting::kPerPoint;
  const Eigen::Vector3d origin(0.0, 0.0, 1.0);
  std::vector<Eigen::Vector3f> points;
  for (int i = -30; i <= 30; i += 3) {
    for (int j = -30; j <= 30; j += 5) {
      const float x = static_cast<float>(i) * 0.05f, y = static_cast<float>(j) * 0.05f;
      points.emplace_back(x, y, 0.35f);
      points.emplace_back(std::nextafter(x, 10.0f), std::nextafter(y, -10.0f), 1.6f);
      points.emplace_back(std::nextafter(x, -10.0f), y, std::nextafter(0.05f, 1.0f));
    }
  }
  for (const float r : {3.5f, std::nextafter(3.5f, 10.0f), 3.45f, 3.55f}) {
    points.emplace_back(r, 0.0f, 1.0f);
    points.emplace_back(0.0f, -r, 1.0f);
    points.emplace_back(0.0f, 0.0f, 1.0f + r);
  }
  points.emplace_back(-1.0f, 2.0f, 0.2f);
  points.emplace_back(1.25f, -0.75f, 0.6f);
  ASSERT_NE(points.size() % 4, 0u);
  VoxelMap ours(options);
  octomap::OcTree plain(options.resolution_m);
  const IntegrationStats stats = ours.integrate(points, origin);
  plain.insertPointCloud(to_octomap(points), to_point3d(origin), options.max_range_m);
  // Beyond the range by octomath's float norm, as computeUpdate tests it (1 + the float above 3.5
  // rounds back to 4.5: at the limit, not beyond).
  std::size_t beyond = 0;
  for (const auto& q : points)
    beyond += (octomap::point3d(q.x(), q.y(), q.z()) - to_point3d(origin)).norm() > 3.5 ? 1 : 0;
  EXPECT_EQ(beyond, 5u);
  EXPECT_EQ(stats.beyond_max_range, beyond);
  EXPECT_EQ(test::leaf_values(ours.tree()), test::leaf_values(plain));
}

TEST(VoxelMap, UnlimitedRangeWithFarPointsEqualsPlainExactly) {
  // A point 400 m away makes the frame's key box too large for dense flags (hash sets instead).
  VoxelMapOptions options;
  options.max_range_m = -1.0;
  options.ray_casting = RayCasting::kPerPoint;
  VoxelMap ours(options);
  octomap::OcTree plain(options.resolution_m);
  for (Frame f : tour_frames(2, 80, 60, 0.004)) {
    f.points.emplace_back(400.0f, 3.0f, -200.0f);
    ours.integrate(f.points, f.origin);
    plain.insertPointCloud(to_octomap(f.points), to_point3d(f.origin), -1.0);
  }
  EXPECT_EQ(test::leaf_values(ours.tree()), test::leaf_values(plain));
}

TEST(VoxelMap, SingleFrameOfWallWithOnePointPerVoxelEqualsPlainExactly) {
  // A wall at x = 3.0 m sampled with one point per voxel, off the voxel centres.
  std::vector<Eigen::Vector3f> wall;
  for (int iy = -30; iy < 30; ++iy) {
    for (int iz = 0; iz < 40; ++iz) {
      const float jitter = 0.013f * static_cast<float>(((iy + 90) * 7 + iz * 3) % 3);
      wall.emplace_back(3.012f, 0.05f * iy + 0.011f + jitter, 0.05f * iz + 0.019f + jitter);
    }
  }
  const Eigen::Vector3d origin(0.31, 0.13, 1.02);
  VoxelMap ours;
  octomap::OcTree plain(0.05);
  const IntegrationStats stats = ours.integrate(wall, origin);
  plain.insertPointCloud(to_octomap(wall), to_point3d(origin), 3.5);
  EXPECT_EQ(stats.occupied_updates, wall.size());
  EXPECT_EQ(stats.beyond_max_range, 0u);
  EXPECT_EQ(test::leaf_values(ours.tree()), test::leaf_values(plain));
}

TEST(VoxelMap, OneDenseFrameHasPlainsOccupiedSetAndPartOfItsFreeSet) {
  // Many points per voxel: the occupied set is exactly plain's, and the free set of one frame is
  // a subset of plain's (each of our rays is one of plain's rays).
  const auto frames = tour_frames(1, 320, 240, 0.0);
  VoxelMap ours;
  octomap::OcTree plain(0.05);
  ours.integrate(frames[0].points, frames[0].origin);
  plain.insertPointCloud(to_octomap(frames[0].points), to_point3d(frames[0].origin), 3.5);
  const auto a = test::leaf_values(ours.tree());
  const auto b = test::leaf_values(plain);
  std::size_t occ_a = 0, occ_b = 0, free_missing = 0;
  for (const auto& [k, v] : a) {
    const auto it = b.find(k);
    ASSERT_NE(it, b.end());
    ASSERT_EQ(it->second, v);  // same update applied
    if (v > 0) ++occ_a;
  }
  for (const auto& [k, v] : b) {
    if (v > 0) ++occ_b;
    if (v <= 0 && a.count(k) == 0) ++free_missing;
  }
  EXPECT_EQ(occ_a, occ_b);
  EXPECT_LT(static_cast<double>(free_missing), 0.05 * static_cast<double>(b.size()));
}

TEST(VoxelMap, RealisticSequenceAgreesWithInsertPointCloud) {
  VoxelMap ours;
  octomap::OcTree plain(0.05);
  for (const Frame& f : tour_frames(6, 320, 240, 0.005)) {
    ours.integrate(f.points, f.origin);
    plain.insertPointCloud(to_octomap(f.points), to_point3d(f.origin), 3.5);
  }
  const test::Agreement ag = test::agreement(ours.tree(), plain);
  // The library's comparison (used by `coseek bench mapping`) against the test's brute force.
  const VoxelAgreement lib = compare_voxels(ours.tree(), plain);
  EXPECT_DOUBLE_EQ(lib.occupied_jaccard, ag.occupied);
  EXPECT_DOUBLE_EQ(lib.free_jaccard, ag.free);
  EXPECT_LT(lib.free_jaccard, 1.0);  // per-voxel casting does differ from per-point casting
  RecordProperty("occupied_agreement", std::to_string(ag.occupied));
  RecordProperty("free_agreement", std::to_string(ag.free));
  std::cout << "occupied agreement " << ag.occupied << ", free agreement " << ag.free << "\n";
  EXPECT_GE(ag.occupied, 0.98);
  EXPECT_GE(ag.free, 0.95);
}

TEST(VoxelMap, NonFinitePointsAreDroppedAndCounted) {
  const auto frames = tour_frames(1, 80, 60, 0.003);
  std::vector<Eigen::Vector3f> dirty = frames[0].points;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  dirty.insert(dirty.begin() + 3, Eigen::Vector3f(nan, 1.0f, 1.0f));
  dirty.emplace_back(1.0f, inf, 0.5f);
  dirty.emplace_back(1.0f, 1.0f, -inf);
  VoxelMap clean_map, dirty_map;
  const IntegrationStats clean = clean_map.integrate(frames[0].points, frames[0].origin);
  const IntegrationStats stats = dirty_map.integrate(dirty, frames[0].origin);
  EXPECT_EQ(clean.dropped_nonfinite, 0u);
  EXPECT_EQ(stats.dropped_nonfinite, 3u);
  EXPECT_EQ(stats.points_in, frames[0].points.size() + 3);
  EXPECT_EQ(test::leaf_values(dirty_map.tree()), test::leaf_values(clean_map.tree()));
}

TEST(VoxelMap, PointsBeyondMaxRangeOnlyCarveFreeSpace) {
  VoxelMap map;
  const Eigen::Vector3d origin(0.0, 0.0, 1.0);
  const IntegrationStats stats = map.integrate({Eigen::Vector3f(5.0f, 0.0f, 1.0f)}, origin);
  EXPECT_EQ(stats.beyond_max_range, 1u);
  EXPECT_EQ(stats.occupied_updates, 0u);
  EXPECT_EQ(map.state_at({5.0, 0.0, 1.0}), VoxelState::kUnknown);
  EXPECT_EQ(map.state_at({3.0, 0.0, 1.0}), VoxelState::kFree);
  EXPECT_EQ(map.state_at({3.7, 0.0, 1.0}), VoxelState::kUnknown);
}

TEST(VoxelMap, LastChangesListExactlyTheVoxelsWhoseStateChanged) {
  const auto frames = tour_frames(3, 120, 90, 0.004);
  VoxelMap map;
  for (const Frame& f : frames) {
    const auto before = test::leaf_values(map.tree());
    map.integrate(f.points, f.origin);
    const auto after = test::leaf_values(map.tree());
    auto state_of = [](const auto& values, std::uint64_t k) {
      const auto it = values.find(k);
      if (it == values.end()) return VoxelState::kUnknown;
      return it->second > 0.0f ? VoxelState::kOccupied : VoxelState::kFree;
    };
    std::set<std::tuple<std::uint64_t, int, int>> expected, actual;
    for (const auto& [k, v] : after) {
      const VoxelState b = state_of(before, k), a = state_of(after, k);
      if (a != b) expected.insert({k, static_cast<int>(b), static_cast<int>(a)});
    }
    for (const VoxelChange& c : map.last_changes()) {
      const std::uint64_t k = static_cast<std::uint64_t>(c.key[0]) |
                              (static_cast<std::uint64_t>(c.key[1]) << 16) |
                              (static_cast<std::uint64_t>(c.key[2]) << 32);
      actual.insert({k, static_cast<int>(c.before), static_cast<int>(c.after)});
    }
    EXPECT_EQ(actual.size(), map.last_changes().size());  // no voxel listed twice
    EXPECT_EQ(actual, expected);
  }
}

VoxelMap small_map() {
  VoxelMap map;
  for (const Frame& f : tour_frames(2, 120, 90, 0.004)) map.integrate(f.points, f.origin);
  return map;
}

TEST(VoxelMap, FullFileRoundTripKeepsLeavesAndValues) {
  const VoxelMap map = small_map();
  const fs::path file = scratch_dir("voxel_map") / "round_trip.ot";
  map.save(file);
  const VoxelMap loaded = VoxelMap::load(file);
  EXPECT_EQ(loaded.resolution_m(), map.resolution_m());
  EXPECT_EQ(test::leaf_values(loaded.tree()), test::leaf_values(map.tree()));
}

TEST(VoxelMap, BinaryFileRoundTripKeepsOccupancy) {
  const VoxelMap map = small_map();
  const fs::path file = scratch_dir("voxel_map") / "round_trip.bt";
  map.save(file);
  const VoxelMap loaded = VoxelMap::load(file);
  // .bt stores occupied / free only: values come back at the clamping bounds.
  const auto a = test::leaf_values(map.tree());
  const auto b = test::leaf_values(loaded.tree());
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [k, v] : a) {
    const auto it = b.find(k);
    ASSERT_NE(it, b.end());
    EXPECT_EQ(it->second > 0.0f, v > 0.0f);
    EXPECT_FLOAT_EQ(it->second, v > 0.0f ? loaded.tree().getClampingThresMaxLog()
                                         : loaded.tree().getClampingThresMinLog());
  }
  // Saving again gives the same bytes.
  const fs::path again = scratch_dir("voxel_map") / "round_trip_again.bt";
  loaded.save(again);
  std::ifstream f1(file, std::ios::binary), f2(again, std::ios::binary);
  const std::string s1((std::istreambuf_iterator<char>(f1)), {});
  const std::string s2((std::istreambuf_iterator<char>(f2)), {});
  EXPECT_EQ(s1, s2);
}

void expect_error_naming(const fs::path& file, const std::string& what) {
  try {
    (void)VoxelMap::load(file);
    FAIL() << "no error for " << file;
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find(what), std::string::npos) << message;
  }
}

void truncate_copy(const fs::path& from, const fs::path& to, double keep) {
  std::ifstream in(from, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  bytes.resize(static_cast<std::size_t>(keep * static_cast<double>(bytes.size())));
  std::ofstream(to, std::ios::binary) << bytes;
}

TEST(VoxelMap, TruncatedFilesGiveAClearError) {
  const VoxelMap map = small_map();
  const fs::path dir = scratch_dir("voxel_map");
  for (const std::string ext : {".bt", ".ot"}) {
    const fs::path good = dir / ("whole" + ext);
    map.save(good);
    const fs::path cut = dir / ("truncated" + ext);
    truncate_copy(good, cut, 0.6);
    expect_error_naming(cut, "truncated");
    const fs::path header_only = dir / ("header_only" + ext);
    truncate_copy(good, header_only, 0.02);
    expect_error_naming(header_only, "truncated");
  }
  expect_error_naming(dir / "missing.bt", "cannot open");
  EXPECT_THROW(map.save(dir / "map.pcd"), Error);
}

}  // namespace
}  // namespace coseek::mapping
