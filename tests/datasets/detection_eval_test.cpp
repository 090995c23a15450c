// Detection evaluation against analytic answers: polygon IoU, one-to-one desk matching, frontier
// cells with a distance tolerance; and the object map's merging across frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "coseek/datasets/detection_eval.hpp"
#include "coseek/geometry/polygon.hpp"
#include "coseek/perception/object_map.hpp"

namespace coseek::datasets {
namespace {

using Polygon = std::vector<Eigen::Vector2d>;

Polygon rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

TEST(DetectionEval, PolygonIouIsAnalytic) {
  EXPECT_NEAR(polygon_iou(rect(0, 0, 1, 1), rect(0, 0, 1, 1)), 1.0, 1e-12);
  // Half overlap: 0.5 / 1.5.
  EXPECT_NEAR(polygon_iou(rect(0, 0, 1, 1), rect(0.5, 0, 1.5, 1)), 1.0 / 3.0, 1e-12);
  // Orientation does not matter.
  Polygon cw = rect(0.5, 0, 1.5, 1);
  std::reverse(cw.begin(), cw.end());
  EXPECT_NEAR(polygon_iou(rect(0, 0, 1, 1), cw), 1.0 / 3.0, 1e-12);
  // A square and the same square turned 45 degrees about its centre: the octagon has area
  // 2 (sqrt 2 - 1) = 0.828..., the union 2 - that.
  const double h = std::sqrt(0.5);
  const Polygon diamond = {{0.5, 0.5 - h}, {0.5 + h, 0.5}, {0.5, 0.5 + h}, {0.5 - h, 0.5}};
  const double inter = 2.0 * (std::sqrt(2.0) - 1.0);
  EXPECT_NEAR(polygon_iou(rect(0, 0, 1, 1), diamond), inter / (2.0 - inter), 1e-9);
  EXPECT_EQ(polygon_iou(rect(0, 0, 1, 1), rect(2, 2, 3, 3)), 0.0);
  EXPECT_EQ(polygon_iou(rect(0, 0, 1, 1), {{0, 0}, {1, 1}}), 0.0);  // degenerate
  EXPECT_NEAR(geometry::polygon_centroid(rect(1, 2, 3, 6)).x(), 2.0, 1e-12);
  EXPECT_NEAR(geometry::polygon_centroid(rect(1, 2, 3, 6)).y(), 4.0, 1e-12);
}

TEST(DetectionEval, DesksMatchOneToOneAboveTheThreshold) {
  SceneTruth truth;
  truth.desks.push_back({1, rect(0, 0, 1.2, 0.7), 0.72});
  truth.desks.push_back({2, rect(3, 0, 4.2, 0.7), 0.75});
  truth.desks.push_back({3, rect(6, 0, 7.2, 0.7), 0.72});  // not detected
  std::vector<perception::Desk> det(4);
  det[0] = {7, rect(0.05, 0, 1.25, 0.7), 0.73, 0.84, 1.0};  // truth 1, shifted 5 cm
  det[1] = {8, rect(3, 0, 3.6, 0.7), 0.70, 0.42, 1.0};      // half of truth 2: IoU 0.5
  det[2] = {9, rect(3, 0, 4.2, 0.7), 0.75, 0.84, 1.0};      // truth 2 exactly: wins
  det[3] = {10, rect(10, 0, 11, 1), 0.72, 1.0, 1.0};        // nothing there
  const DeskEvaluation ev = evaluate_desks(det, truth);
  ASSERT_EQ(ev.matches.size(), 2u);
  EXPECT_EQ(ev.matches[0].truth_id, 1);
  EXPECT_EQ(ev.matches[0].detected_id, 7);
  EXPECT_NEAR(ev.matches[0].iou, 1.15 / 1.25, 1e-9);
  EXPECT_NEAR(ev.matches[0].centroid_error_m, 0.05, 1e-9);
  EXPECT_NEAR(ev.matches[0].height_error_m, 0.01, 1e-9);
  EXPECT_EQ(ev.matches[1].truth_id, 2);
  EXPECT_EQ(ev.matches[1].detected_id, 9);
  EXPECT_NEAR(ev.precision(), 2.0 / 4.0, 1e-12);
  EXPECT_NEAR(ev.recall(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(ev.mean_iou(), 0.5 * (1.15 / 1.25 + 1.0), 1e-9);
}

mapping::Frontier frontier_of(std::vector<geometry::Cell> cells) {
  mapping::Frontier f;
  f.cells = std::move(cells);
  return f;
}

TEST(DetectionEval, FrontierCellsWithinToleranceOnShiftedGrids) {
  geometry::Grid2 g;
  g.resolution = 0.05;
  g.width = 20;
  g.height = 20;
  // The reference grid starts one cell further left: cell x on g is cell x + 1 on r.
  geometry::Grid2 r = g;
  r.origin_x = -0.05;
  r.width = 21;
  std::vector<geometry::Cell> row, ref_row;
  for (int x = 0; x < 10; ++x) row.push_back({x, 5});
  for (int x = 1; x <= 10; ++x) ref_row.push_back({x, 6});  // the same cells, one row up
  ref_row.push_back({18, 15});                              // far from anything detected
  const auto exact = evaluate_frontiers(g, {frontier_of(row)}, r, {frontier_of(ref_row)}, 0.0);
  EXPECT_EQ(exact.detected_cells, 10u);
  EXPECT_EQ(exact.reference_cells, 11u);
  EXPECT_EQ(exact.detected_near_reference, 0u);
  const auto one = evaluate_frontiers(g, {frontier_of(row)}, r, {frontier_of(ref_row)}, 0.05);
  EXPECT_EQ(one.detected_near_reference, 10u);
  EXPECT_EQ(one.reference_near_detected, 10u);
  EXPECT_DOUBLE_EQ(one.precision(), 1.0);
  EXPECT_NEAR(one.recall(), 10.0 / 11.0, 1e-12);
}

TEST(ObjectMap, DetectionsMergeByDistanceAndLandOnTheirDesk) {
  perception::ObjectMap map;
  auto det = [](double x, double y, double z) {
    perception::Detection d;
    d.world_point = Eigen::Vector3d(x, y, z);
    return d;
  };
  perception::Detection person = det(1, 1, 0);
  person.kind = perception::DetectionKind::kPerson;
  perception::Detection no_depth;
  map.add({det(0.5, 0.3, 0.76), det(2.0, 0.3, 0.76), person, no_depth}, 0.0);
  map.add({det(0.56, 0.3, 0.76), det(2.3, 0.3, 0.76)}, 1.0);  // 0.06 and 0.3 m away
  ASSERT_EQ(map.objects().size(), 3u);
  EXPECT_EQ(map.objects()[0].observations, 2u);
  EXPECT_NEAR(map.objects()[0].position_world.x(), 0.53, 1e-12);
  EXPECT_DOUBLE_EQ(map.objects()[0].last_seen_s, 1.0);
  EXPECT_EQ(map.objects()[1].observations, 1u);
  EXPECT_EQ(map.objects()[2].observations, 1u);
  std::vector<perception::Desk> desks(1);
  desks[0] = {4, rect(0, 0, 1.2, 0.7), 0.72, 0.84, 1.0};
  const std::vector<int> on = perception::assign_objects(map.objects(), desks);
  EXPECT_EQ(on, (std::vector<int>{4, 0, 0}));
}

}  // namespace
}  // namespace coseek::datasets
