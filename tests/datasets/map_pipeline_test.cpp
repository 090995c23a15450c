// The map pipeline (map_sequence) on a recorded tour of the shipped office, checked against the
// scene's ground truth.
#include "coseek/datasets/map_sequence.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "coseek/core/error.hpp"
#include "coseek/datasets/tum.hpp"
#include "coseek/geometry/pointing.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/recorder.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/tour.hpp"
#include "datasets/test_dirs.hpp"

namespace coseek::datasets {
namespace {

namespace fs = std::filesystem;
using perception::FramePrefilter;
using perception::MapPipeline;
using perception::MapPipelineOptions;
using perception::MapPipelineStats;
using perception::OccupancySource;
using perception::projected_band;

sim::Scene office() {
  return sim::load_scene(std::string(COSEEK_SOURCE_DIR) + "/datasets/scenes/office.yaml");
}

// The whole office tour, recorded once for the suite: noise-free 480x360 depth at 1 Hz (every
// viewpoint is held for 2 s, so each desk is seen from its viewpoint), laser at 2 Hz; the
// smallest desk coverage is then 98.6 % (640x480: 100 %). At 320x240
// the far half of a 2 m desk seen at a grazing angle gets too few hits per 5 cm voxel against the
// misses of rays passing just above it, and the slice loses some of its cells.
const fs::path& office_tour() {
  static const fs::path dir = [] {
    const fs::path root = test::scratch_dir("map_pipeline");
    const sim::Scene scene = office();
    const sim::TourPlan plan = sim::plan_tour(scene);
    sim::RecordOptions o;
    o.noise = false;
    o.rgbd_hz = 1.0;
    o.laser_hz = 2.0;
    o.camera.intrinsics = perception::CameraIntrinsics::from_fov(480, 360, 58.0, 45.0);
    (void)sim::record_sequence(scene, plan.trajectory, o, root / "office_tour");
    return root / "office_tour";
  }();
  return dir;
}

double distance_to_boundary(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  double best = 1e300;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d ab = poly[i] - poly[j];
    const double t = std::clamp((p - poly[j]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (poly[j] + t * ab - p).norm());
  }
  return best;
}

// Ground truth: cells of `grid` where some scene primitive reaches into [z_min, z_max], grown by
// `inflate_m`.
std::vector<std::uint8_t> truth_mask(const geometry::Grid2& grid, double z_min, double z_max,
                                     double inflate_m) {
  const sim::Scene scene = office();
  const sim::ScenePrimitives prims = sim::build_primitives(scene, sim::place_targets(scene, 1));
  return sim::rasterize_obstacles(prims, grid, z_min, z_max, inflate_m);
}

TEST(MapPipeline, OfficeTourSliceCoversEveryDeskTopAndNoShelfTop) {
  MapPipeline pipeline;
  const std::optional<SceneTruth> read = map_sequence(pipeline, office_tour());
  ASSERT_TRUE(read.has_value());
  const SceneTruth& truth = *read;
  const mapping::HeightSlice* slice = pipeline.slice();
  ASSERT_NE(slice, nullptr);
  const geometry::Grid2& g = slice->grid();
  EXPECT_EQ(g, pipeline.occupancy().grid());
  EXPECT_GT(pipeline.stats().frames, 150u);
  EXPECT_GT(pipeline.stats().scans, 300u);
  ASSERT_EQ(truth.desks.size(), 15u);

  // Every desk top: at least 95 % of the cells whose centre lies inside its polygon.
  for (const DeskTruth& d : truth.desks) {
    int cells = 0, covered = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const geometry::Cell c = g.cell_at(i);
      if (!geometry::point_in_polygon(d.polygon, g.center_of(c))) continue;
      ++cells;
      covered += slice->occupied(c) ? 1 : 0;
    }
    ASSERT_GT(cells, 100) << "desk " << d.id;
    EXPECT_GE(covered, 0.95 * cells) << "desk " << d.id << ": " << covered << " of " << cells;
  }

  // Shelf, cabinet, partition and plant tops lie above the band: no cell of a top (its
  // footprint's interior, 0.1 m in from the sides that are in the band) is marked.
  int checked = 0;
  for (const ObstacleTruth& o : truth.obstacles) {
    if (o.kind == "chair") continue;
    ASSERT_GT(o.top_height_m, pipeline.options().slice.max_z_m) << o.name;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const geometry::Cell c = g.cell_at(i);
      const Eigen::Vector2d p = g.center_of(c);
      if (!geometry::point_in_polygon(o.footprint, p) || distance_to_boundary(o.footprint, p) < 0.1)
        continue;
      ++checked;
      EXPECT_FALSE(slice->occupied(c)) << o.name << " cell " << c.x << "," << c.y;
    }
  }
  EXPECT_GT(checked, 100);

  // Nothing is marked where the scene has nothing in the band (one cell of slack for the
  // voxel and cell boundaries).
  const std::vector<std::uint8_t> band =
      truth_mask(g, pipeline.options().slice.min_z_m, pipeline.options().slice.max_z_m, 0.05);
  std::size_t marked = 0, unexplained = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!slice->occupied(g.cell_at(i))) continue;
    ++marked;
    unexplained += band[i] ? 0 : 1;
  }
  EXPECT_GT(marked, 1000u);
  EXPECT_EQ(unexplained, 0u) << "of " << marked;
  EXPECT_EQ(pipeline.stats().slice_cells, marked);
  EXPECT_EQ(pipeline.label_map().count(mapping::kSeenByRobot), marked);
}

TEST(MapPipeline, LaserOccupancyMatchesTheSceneAndFrontiersEqualARecomputation) {
  MapPipelineOptions o;
  o.max_frames = 40;
  MapPipeline pipeline(o);
  map_sequence(pipeline, office_tour());
  EXPECT_EQ(pipeline.stats().frames, 40u);
  EXPECT_EQ(pipeline.stats().occupancy_source, OccupancySource::kLaserScans);
  const mapping::OccupancyGrid& grid = pipeline.occupancy();
  const geometry::Grid2& g = grid.grid();
  // Occupied cells lie on obstacles at the laser's height (0.3 m), one cell of slack.
  const std::vector<std::uint8_t> laser_band = truth_mask(g, 0.25, 0.35, 0.05);
  std::size_t occupied = 0, wrong = 0, free = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (grid.state(i) == mapping::CellState::kOccupied) {
      ++occupied;
      wrong += laser_band[i] ? 0 : 1;
    }
    free += grid.state(i) == mapping::CellState::kFree ? 1 : 0;
  }
  EXPECT_GT(occupied, 500u);
  EXPECT_GT(free, 10000u);
  EXPECT_LE(wrong, occupied / 200) << wrong << " of " << occupied;
  // The robot's path is free.
  for (const Eigen::Vector2d& p : pipeline.path())
    EXPECT_EQ(grid.state(g.cell_of(p)), mapping::CellState::kFree);

  // The incremental frontiers equal a full recomputation on the final grid.
  mapping::FrontierMap full(mapping::FrontierOptions{o.frontier_min_length_m, true});
  full.recompute(grid);
  ASSERT_EQ(full.frontiers().size(), pipeline.frontiers().frontiers().size());
  ASSERT_GT(full.frontiers().size(), 0u);
  for (std::size_t i = 0; i < full.frontiers().size(); ++i) {
    const auto& a = full.frontiers()[i].cells;
    const auto& b = pipeline.frontiers().frontiers()[i].cells;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]);
  }
}

TEST(MapPipeline, WithoutScansProjectsTheVoxelMap) {
  MapPipelineOptions o;
  o.use_scans = false;
  o.max_frames = 40;
  MapPipeline pipeline(o);
  map_sequence(pipeline, office_tour());
  EXPECT_EQ(pipeline.stats().scans, 0u);
  EXPECT_EQ(pipeline.stats().occupancy_source, OccupancySource::kProjectedVoxels);
  const mapping::OccupancyGrid& grid = pipeline.occupancy();
  const geometry::Grid2& g = grid.grid();
  const std::vector<std::uint8_t> low =
      truth_mask(g, o.projected_min_z_m, o.projected_max_z_m, 0.05);
  std::size_t occupied = 0, wrong = 0, free = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const mapping::CellState s = grid.state(i);
    if (s == mapping::CellState::kOccupied) {
      ++occupied;
      wrong += low[i] ? 0 : 1;
    }
    free += s == mapping::CellState::kFree ? 1 : 0;
  }
  EXPECT_GT(occupied, 100u);
  EXPECT_GT(free, 2000u);
  EXPECT_EQ(wrong, 0u) << "of " << occupied;
  // The projected grid is the projected slice of the final tree, cell for cell.
  mapping::HeightSlice reference(g, pipeline.voxel_map().resolution_m(), projected_band(o));
  reference.recompute(pipeline.voxel_map().tree());
  for (std::size_t i = 0; i < g.size(); ++i) {
    const mapping::VoxelState v = reference.state(g.cell_at(i));
    ASSERT_EQ(static_cast<int>(grid.state(i)), static_cast<int>(v)) << i;
  }
  mapping::FrontierMap full(mapping::FrontierOptions{o.frontier_min_length_m, true});
  full.recompute(g, grid.states());
  EXPECT_EQ(full.frontiers().size(), pipeline.frontiers().frontiers().size());
}

TEST(MapPipeline, SameInputGivesTheSameMaps) {
  MapPipelineOptions o;
  o.max_frames = 12;
  o.frame_stride = 3;
  MapPipeline a(o), b(o);
  map_sequence(a, office_tour());
  map_sequence(b, office_tour());
  EXPECT_EQ(a.stats().frames, 12u);
  EXPECT_EQ(a.occupancy().grid(), b.occupancy().grid());
  EXPECT_EQ(a.occupancy().states(), b.occupancy().states());
  const fs::path dir = test::scratch_dir("map_pipeline_determinism");
  a.voxel_map().save(dir / "a.bt");
  b.voxel_map().save(dir / "b.bt");
  EXPECT_EQ(test::file_bytes(dir / "a.bt"), test::file_bytes(dir / "b.bt"));
  EXPECT_EQ(a.label_map().coverage_layer(), b.label_map().coverage_layer());
}

// The robot's prefilter: the range pass alone, the voxel map keeping one endpoint per voxel.
// What matters for the robot is the same as with the PCL pipeline: every desk top appears in the
// desk-height slice as fully, and nothing appears where the scene has nothing in the band. Rays go
// to the first point of each voxel instead of to a 2.5 cm centroid, so voxels at grazing angles
// can end up occupied or free in one and not the other.
TEST(MapPipeline, VoxelKeyPrefilterMapsLikeThePclPipeline) {
  MapPipelineOptions o;
  o.use_scans = false;
  o.depth_stride = 2;
  MapPipeline pcl(o), key(o);
  const SceneTruth truth = read_scene_truth(office_tour() / "scene_truth.json");
  ASSERT_TRUE(set_bounds_from_truth(pcl, truth));
  ASSERT_TRUE(set_bounds_from_truth(key, truth));
  const TumSequence seq = TumSequence::open(office_tour());
  for (std::size_t i = 0; i < seq.size(); i += 3) {
    const perception::RgbdFrame frame = seq.load(i);
    pcl.integrate_frame(frame);
    key.integrate_frame(frame, FramePrefilter::kVoxelKey);
  }
  const mapping::VoxelAgreement a =
      mapping::compare_voxels(pcl.voxel_map().tree(), key.voxel_map().tree());
  EXPECT_GT(a.occupied_a, 1000u);
  EXPECT_GT(a.occupied_jaccard, 0.94);
  EXPECT_GT(a.free_jaccard, 0.97);
  ASSERT_EQ(pcl.occupancy().grid(), key.occupancy().grid());
  const geometry::Grid2& g = pcl.occupancy().grid();
  for (const DeskTruth& d : truth.desks) {
    int cells = 0, by_pcl = 0, by_key = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const geometry::Cell c = g.cell_at(i);
      if (!geometry::point_in_polygon(d.polygon, g.center_of(c))) continue;
      ++cells;
      by_pcl += pcl.slice()->occupied(c) ? 1 : 0;
      by_key += key.slice()->occupied(c) ? 1 : 0;
    }
    ASSERT_GT(cells, 100) << "desk " << d.id;
    EXPECT_GE(by_key, by_pcl - cells / 50)
        << "desk " << d.id << ": " << by_key << " vs " << by_pcl << " of " << cells;
  }
  const std::vector<std::uint8_t> band = truth_mask(g, o.slice.min_z_m, o.slice.max_z_m, 0.05);
  std::size_t marked = 0, unexplained = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!key.slice()->occupied(g.cell_at(i))) continue;
    ++marked;
    unexplained += band[i] ? 0 : 1;
  }
  EXPECT_GT(marked, 1000u);
  EXPECT_EQ(unexplained, 0u) << "of " << marked;
  // The same pixels are looked at and dropped; none is merged, so more points reach the map.
  const MapPipelineStats& ps = pcl.stats();
  const MapPipelineStats& ks = key.stats();
  EXPECT_EQ(ks.points_in, ps.points_in);
  EXPECT_EQ(ks.dropped_invalid, ps.dropped_invalid);
  EXPECT_EQ(ks.dropped_out_of_range, ps.dropped_out_of_range);
  EXPECT_EQ(ks.dropped_filter, ps.dropped_filter);
  EXPECT_EQ(ks.merged_voxel, 0u);
  EXPECT_GT(ps.merged_voxel, 0u);
  EXPECT_EQ(ks.points_filtered, ps.points_filtered + ps.merged_voxel);
}

TEST(MapPipeline, BadOptionsAreRejected) {
  MapPipelineOptions o;
  o.frame_stride = 0;
  EXPECT_THROW(MapPipeline{o}, coseek::Error);
  o = {};
  o.slice.min_z_m = 1.0;
  o.slice.max_z_m = 0.5;
  EXPECT_THROW(MapPipeline{o}, coseek::Error);
}

}  // namespace
}  // namespace coseek::datasets
