// Target and person detection on frames rendered by the simulator, checked against the renderer's
// ground-truth label image and the scene's true object positions.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <thread>
#include <vector>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/geometry/pose.hpp"
#include "coseek/perception/color_detector.hpp"
#include "coseek/perception/detector.hpp"
#include "coseek/sim/primitives.hpp"
#include "coseek/sim/scene.hpp"
#include "coseek/sim/sensors.hpp"

namespace coseek::perception {
namespace {

using geometry::Pose2;
using sim::ElementKind;

const Eigen::Vector2d kPersonXy(3.8, 1.1);

sim::Wall make_wall(Eigen::Vector2d from, Eigen::Vector2d to) {
  sim::Wall w;
  w.from = from;
  w.to = to;
  return w;
}

// A 5 x 4 m room: two brown desks with an apple each, a green plant (a hue near the clothing's),
// a grey cabinet, a chair; the person stands in the free part of the room.
sim::Scene small_scene() {
  sim::Scene s;
  s.name = "detection-test";
  s.walls = {make_wall({0, 0}, {5, 0}), make_wall({5, 0}, {5, 4}), make_wall({5, 4}, {0, 4}),
             make_wall({0, 4}, {0, 0})};
  sim::Desk d1;
  d1.id = 1;
  d1.center = {2.5, 2.0};
  s.desks.push_back(d1);
  sim::Desk d2;
  d2.id = 2;
  d2.center = {2.4, 3.35};
  d2.yaw_rad = 0.2;
  d2.top_height_m = 0.76;
  s.desks.push_back(d2);
  sim::Box plant;
  plant.name = "plant";
  plant.kind = "plant";
  plant.center = {0.5, 3.4};
  plant.size_m = {0.5, 0.5, 1.2};
  plant.color = {60, 130, 60};
  s.boxes.push_back(plant);
  sim::Box cabinet;
  cabinet.name = "cabinet";
  cabinet.kind = "cabinet";
  cabinet.center = {4.5, 3.6};
  cabinet.size_m = {0.8, 0.5, 1.0};
  s.boxes.push_back(cabinet);
  sim::Box pole;  // a coat stand: seen from (1.4, 0.7) it splits the person's body in two
  pole.name = "pole";
  pole.center = {2.8, 0.9333};
  pole.size_m = {0.08, 0.08, 1.8};
  pole.color = {90, 90, 95};
  s.boxes.push_back(pole);
  sim::Chair chair;
  chair.center = {2.5, 1.3};
  s.chairs.push_back(chair);
  s.targets.fixed = {{1, {0.2, 0.1}}, {2, {-0.3, -0.1}}};
  return s;
}

std::vector<DeskSurface> desk_surfaces(const sim::Scene& scene) {
  std::vector<DeskSurface> out;
  for (const sim::Desk& d : scene.desks) {
    const auto c = d.corners();
    out.push_back({d.id, {c.begin(), c.end()}, d.top_height_m});
  }
  return out;
}

// The head aimed at world point `at` from a robot standing at `base_xy`.
Eigen::Isometry3d look_at(const Eigen::Vector2d& base_xy, const Eigen::Vector3d& at) {
  const sim::HeadOptions head;
  const Eigen::Vector2d d = at.head<2>() - base_xy;
  const double yaw = std::atan2(d.y(), d.x());
  const double tilt = std::atan2(at.z() - head.mount_height_m, d.norm());
  return sim::camera_pose(Pose2{base_xy.x(), base_xy.y(), yaw}, 0.0, tilt, head);
}

struct Overlap {
  long detected = 0;  // detector region pixels
  long truth = 0;     // label pixels
  long both = 0;
  [[nodiscard]] double precision() const {
    return detected > 0 ? static_cast<double>(both) / detected : 0.0;
  }
  [[nodiscard]] double recall() const {
    return truth > 0 ? static_cast<double>(both) / truth : 0.0;
  }
};

// Pixel overlap of the regions of `kind` with the label pixels of `truth_kind`.
Overlap overlap(const RgbdFrame& frame, const std::vector<Detection>& detections,
                DetectionKind kind, ElementKind truth_kind) {
  std::vector<std::uint8_t> mine(frame.labels.size(), 0);
  for (const Detection& d : detections) {
    if (d.kind != kind) continue;
    for (std::uint32_t i : d.pixels) mine[i] = 1;
  }
  Overlap o;
  for (std::size_t i = 0; i < frame.labels.size(); ++i) {
    const bool t = sim::label_kind(frame.labels[i]) == truth_kind;
    o.detected += mine[i];
    o.truth += t;
    o.both += (mine[i] && t);
  }
  return o;
}

// The label index most of the region's pixels carry (-1 when none is of `truth_kind`).
int majority_index(const RgbdFrame& frame, const Detection& d, ElementKind truth_kind) {
  std::map<int, int> votes;
  for (std::uint32_t i : d.pixels) {
    if (sim::label_kind(frame.labels[i]) == truth_kind) ++votes[sim::label_index(frame.labels[i])];
  }
  int best = -1, best_votes = 0;
  for (const auto& [index, n] : votes) {
    if (n > best_votes) best = index, best_votes = n;
  }
  return best;
}

int count_kind(const std::vector<Detection>& ds, DetectionKind kind) {
  return static_cast<int>(
      std::count_if(ds.begin(), ds.end(), [&](const Detection& d) { return d.kind == kind; }));
}

class TargetDetectionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new sim::Scene(small_scene());
    targets_ = new std::vector<sim::Target>(sim::place_targets(*scene_, 1));
    renderer_ = new sim::Renderer(sim::build_primitives(*scene_, *targets_));
    empty_renderer_ = new sim::Renderer(sim::build_primitives(*scene_, {}));
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete empty_renderer_;
    delete targets_;
    delete scene_;
  }
  static RgbdFrame render(const sim::Renderer& r, const Eigen::Isometry3d& pose, std::uint64_t n) {
    coseek::Rng rng(coseek::derive_seed(7, "camera", n));
    return r.render_rgbd(pose, 0.1 * static_cast<double>(n), rng);
  }
  static ColorDetectorOptions keep_pixels() {
    ColorDetectorOptions o;
    o.keep_region_pixels = true;
    return o;
  }

  static sim::Scene* scene_;
  static std::vector<sim::Target>* targets_;
  static sim::Renderer* renderer_;
  static sim::Renderer* empty_renderer_;
};
sim::Scene* TargetDetectionTest::scene_ = nullptr;
std::vector<sim::Target>* TargetDetectionTest::targets_ = nullptr;
sim::Renderer* TargetDetectionTest::renderer_ = nullptr;
sim::Renderer* TargetDetectionTest::empty_renderer_ = nullptr;

// Several views of both apples (person out of view): the detected region matches the target label
// pixel for pixel up to the rim the 3 x 3 opening trims, the world point lies on the apple's
// visible surface, and it is assigned to the desk the apple rests on.
TEST_F(TargetDetectionTest, TargetsMatchLabelImageAndWorld) {
  const ColorDetector detector(keep_pixels());
  const std::vector<DeskSurface> desks = desk_surfaces(*scene_);
  const Eigen::Vector3d between = 0.5 * ((*targets_)[0].center + (*targets_)[1].center);
  const std::vector<Eigen::Vector2d> bases = {{1.0, 1.2}, {0.9, 2.7}, {1.3, 0.6}, {4.0, 2.7}};
  Overlap total;
  int matched = 0;
  for (std::size_t f = 0; f < bases.size(); ++f) {
    renderer_->set_person(std::nullopt);
    const RgbdFrame frame = render(*renderer_, look_at(bases[f], between), f);
    const std::vector<Detection> ds = detector.detect(frame);
    const Overlap o = overlap(frame, ds, DetectionKind::kTarget, ElementKind::kTarget);
    ASSERT_GT(o.truth, 200) << "view " << f << " must show the apples";
    // Per frame. The apple's HSV class contains no other material of the scene (brown desks have
    // hue 15 and saturation 136, the skin 13 and 78, the plant's green hue 60), so every region
    // pixel should be an apple pixel; recall loses only the rim pixels the 3 x 3 opening trims,
    // a few of the >= 200 pixels of an apple at up to 2.7 m.
    EXPECT_GE(o.precision(), 0.99) << "view " << f;
    EXPECT_GE(o.recall(), 0.97) << "view " << f;
    total.detected += o.detected;
    total.truth += o.truth;
    total.both += o.both;
    EXPECT_EQ(count_kind(ds, DetectionKind::kPerson), 0) << "view " << f;
    for (const Detection& d : ds) {
      if (d.kind != DetectionKind::kTarget) continue;
      const int index = majority_index(frame, d, ElementKind::kTarget);
      ASSERT_GE(index, 0) << "view " << f << ": a target region on no apple";
      const sim::Target& truth = (*targets_)[static_cast<std::size_t>(index)];
      ASSERT_TRUE(d.world_point.has_value()) << "view " << f;
      // The visible surface point nearest the camera on the ray to the centre.
      const Eigen::Vector3d eye = frame.world_T_camera.translation();
      const Eigen::Vector3d surface =
          truth.center - truth.radius_m * (truth.center - eye).normalized();
      EXPECT_LT((*d.world_point - surface).norm(), 0.03) << "view " << f << " apple " << index;
      EXPECT_LT((*d.world_point - truth.center).norm(), truth.radius_m + 0.01);
      EXPECT_EQ(assign_to_desk(*d.world_point, desks), std::optional<int>(truth.desk_id))
          << "view " << f << " apple " << index;
      EXPECT_GT(d.confidence, 0.5);
      EXPECT_LE(d.confidence, 1.0);
      EXPECT_TRUE(d.bbox.contains(static_cast<int>(d.centroid_px.x()),
                                  static_cast<int>(d.centroid_px.y())));
      ++matched;
    }
    // One detection per apple in view.
    int visible = 0;
    for (std::size_t t = 0; t < targets_->size(); ++t) {
      long n = 0;
      for (auto l : frame.labels) {
        n += sim::label_kind(l) == ElementKind::kTarget &&
             sim::label_index(l) == static_cast<int>(t);
      }
      visible += n >= 100;
    }
    EXPECT_EQ(count_kind(ds, DetectionKind::kTarget), visible) << "view " << f;
  }
  EXPECT_GE(matched, 6);
  EXPECT_GE(total.precision(), 0.99);
  EXPECT_GE(total.recall(), 0.98);
}

// The person seen from three sides: one detection (in view 0 a pole splits the body into two
// regions, which are merged), its floor point within 5 cm of the true position, the region inside
// the person's label (the skin-coloured head is neither a target nor part of the body region).
TEST_F(TargetDetectionTest, PersonPositionAndNoFalseTargets) {
  const ColorDetector detector(keep_pixels());
  renderer_->set_person(kPersonXy);
  const Eigen::Vector3d chest(kPersonXy.x(), kPersonXy.y(), 0.9);
  const std::vector<Eigen::Vector2d> bases = {{1.4, 0.7}, {4.3, 3.0}, {2.0, 0.5}};
  for (std::size_t f = 0; f < bases.size(); ++f) {
    const RgbdFrame frame = render(*renderer_, look_at(bases[f], chest), 10 + f);
    const std::vector<Detection> ds = detector.detect(frame);
    const Overlap target = overlap(frame, ds, DetectionKind::kTarget, ElementKind::kTarget);
    if (target.truth == 0) {
      EXPECT_EQ(count_kind(ds, DetectionKind::kTarget), 0) << "view " << f;
    }
    ASSERT_EQ(count_kind(ds, DetectionKind::kPerson), 1) << "view " << f;
    const Detection& person = *std::find_if(
        ds.begin(), ds.end(), [](const Detection& d) { return d.kind == DetectionKind::kPerson; });
    const Overlap o = overlap(frame, ds, DetectionKind::kPerson, ElementKind::kPerson);
    EXPECT_GE(o.precision(), 0.99) << "view " << f;
    EXPECT_GE(o.recall(), 0.75) << "view " << f << " (the head is not clothing-coloured)";
    ASSERT_TRUE(person.world_point.has_value());
    EXPECT_DOUBLE_EQ(person.world_point->z(), 0.0);
    if (f == 0) {
      ColorDetectorOptions no_merge = keep_pixels();
      no_merge.person_merge_distance_m = 0.0;
      EXPECT_EQ(count_kind(ColorDetector(no_merge).detect(frame), DetectionKind::kPerson), 2)
          << "the pole should split the body region in this view";
    }
    // The cylinder model puts the estimate within about 1.5 cm here; 5 cm leaves room for noise.
    EXPECT_LT((person.world_point->head<2>() - kPersonXy).norm(), 0.05) << "view " << f;
  }
  renderer_->set_person(std::nullopt);
}

// No apple and no person: desks, walls, floor, chair, cabinet and a green plant yield nothing.
TEST_F(TargetDetectionTest, NothingDetectedWithoutTargetsOrPerson) {
  const ColorDetector detector;
  empty_renderer_->set_person(std::nullopt);
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector3d>> views = {
      {{1.0, 1.2}, {2.5, 2.6, 0.74}},  // both desk tops
      {{2.0, 1.2}, {0.5, 3.4, 0.8}},   // the plant
      {{1.5, 3.0}, {4.5, 3.6, 0.6}},   // the cabinet and the walls
  };
  for (std::size_t f = 0; f < views.size(); ++f) {
    const RgbdFrame frame =
        render(*empty_renderer_, look_at(views[f].first, views[f].second), 20 + f);
    EXPECT_TRUE(detector.detect(frame).empty()) << "view " << f;
  }
}

// A small synthetic frame: a red disc (the target) and a green block (the person) at 2 m.
RgbdFrame synthetic_frame() {
  RgbdFrame f;
  f.intrinsics = CameraIntrinsics::from_fov(80, 60, 58.0, 45.0);
  const int w = f.intrinsics.width, h = f.intrinsics.height;
  f.rgb.assign(static_cast<std::size_t>(w * h * 3), 0);
  f.depth_m.assign(static_cast<std::size_t>(w * h), 2.0f);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = f.pixel(u, v);
      std::array<std::uint8_t, 3> c{150, 110, 70};  // desk brown
      if ((u - 20) * (u - 20) + (v - 30) * (v - 30) <= 36) c = {180, 18, 18};
      if (u >= 50 && u < 70 && v >= 10 && v < 50) c = {20, 160, 60};
      std::copy(c.begin(), c.end(), f.rgb.begin() + static_cast<std::ptrdiff_t>(3 * i));
    }
  }
  return f;
}

// Detected kinds per frame for timestamps 0, 0.1, 0.2, ...
std::vector<std::pair<bool, bool>> outcomes(const ColorDetector& detector, RgbdFrame frame, int n,
                                            bool reverse = false) {
  std::vector<std::pair<bool, bool>> out(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const int i = reverse ? n - 1 - k : k;
    frame.timestamp_s = 0.1 * i;
    const std::vector<Detection> ds = detector.detect(frame);
    out[static_cast<std::size_t>(i)] = {count_kind(ds, DetectionKind::kTarget) > 0,
                                        count_kind(ds, DetectionKind::kPerson) > 0};
  }
  return out;
}

TEST(ColorDetectorMisses, ProbabilityZeroOneAndBetween) {
  const RgbdFrame frame = synthetic_frame();
  {
    const ColorDetector never;
    const std::vector<Detection> ds = never.detect(frame);
    ASSERT_EQ(ds.size(), 2u);
    EXPECT_EQ(ds[0].kind, DetectionKind::kTarget);
    EXPECT_EQ(ds[1].kind, DetectionKind::kPerson);
    EXPECT_NEAR(ds[0].centroid_px.x(), 20.0, 0.01);
    EXPECT_NEAR(ds[0].centroid_px.y(), 30.0, 0.01);
    EXPECT_EQ(ds[1].pixel_count, 20 * 40);
    for (const auto& [t, p] : outcomes(never, frame, 200)) EXPECT_TRUE(t && p);
  }
  {
    ColorDetectorOptions o;
    o.target_miss_probability = 1.0;
    o.person_miss_probability = 1.0;
    const ColorDetector always(o);
    for (const auto& [t, p] : outcomes(always, frame, 200)) EXPECT_FALSE(t || p);
  }
  ColorDetectorOptions o;
  o.target_miss_probability = 0.3;
  o.person_miss_probability = 0.3;
  o.miss_seed = 42;
  const ColorDetector sometimes(o);
  constexpr int kFrames = 1000;
  const auto a = outcomes(sometimes, frame, kFrames);
  int target_missed = 0, person_missed = 0;
  for (const auto& [t, p] : a) {
    target_missed += !t;
    person_missed += !p;
  }
  // Binomial(1000, 0.3): standard deviation 14.5, so +-50 is beyond 3 sigma.
  EXPECT_NEAR(target_missed, 300, 50);
  EXPECT_NEAR(person_missed, 300, 50);
  // Same seed: identical, whatever the order the frames come in; another seed: different.
  EXPECT_EQ(outcomes(sometimes, frame, kFrames, true), a);
  EXPECT_EQ(outcomes(ColorDetector(o), frame, kFrames), a);
  o.miss_seed = 43;
  EXPECT_NE(outcomes(ColorDetector(o), frame, kFrames), a);
}

TEST(ColorDetectorMisses, TargetsAndPersonMissedIndependently) {
  const RgbdFrame frame = synthetic_frame();
  ColorDetectorOptions o;
  o.target_miss_probability = 1.0;
  const auto out = outcomes(ColorDetector(o), frame, 50);
  for (const auto& [t, p] : out) {
    EXPECT_FALSE(t);
    EXPECT_TRUE(p);
  }
}

TEST(ColorDetector, WorldPointsFromDepth) {
  RgbdFrame frame = synthetic_frame();
  frame.world_T_camera.translation() = Eigen::Vector3d(1.0, 2.0, 3.0);
  const ColorDetector detector;
  const std::vector<Detection> ds = detector.detect(frame);
  ASSERT_EQ(ds.size(), 2u);
  ASSERT_TRUE(ds[0].world_point.has_value());
  const Eigen::Vector3d expected =
      frame.world_T_camera * frame.intrinsics.back_project(20.0, 30.0, 2.0);
  EXPECT_LT((*ds[0].world_point - expected).norm(), 1e-6);
  EXPECT_EQ(ds[0].valid_depth_pixels, ds[0].pixel_count);
  // No depth reading at all: still detected in the image, but not placed in the world.
  frame.depth_m.assign(frame.depth_m.size(), 0.0f);
  for (const Detection& d : detector.detect(frame)) {
    EXPECT_FALSE(d.world_point.has_value());
    EXPECT_EQ(d.valid_depth_pixels, 0);
  }
  // Depth with NaN and inf is treated as no reading.
  frame.depth_m.assign(frame.depth_m.size(), std::numeric_limits<float>::quiet_NaN());
  for (const Detection& d : detector.detect(frame)) EXPECT_FALSE(d.world_point.has_value());
}

// One const detector used from several threads at once gives what it gives on one thread.
TEST(ColorDetector, SameResultsFromConcurrentThreads) {
  ColorDetectorOptions o;
  o.keep_region_pixels = true;
  o.target_miss_probability = 0.5;
  o.miss_seed = 3;
  const ColorDetector detector(o);
  RgbdFrame small = synthetic_frame();
  RgbdFrame wide = synthetic_frame();  // the same pixels as 160 x 30: buffers get resized
  wide.intrinsics = CameraIntrinsics::from_fov(160, 30, 58.0, 45.0);
  auto signature = [&](int thread) {
    std::vector<std::vector<std::uint32_t>> out;
    for (int k = 0; k < 200; ++k) {
      RgbdFrame& f = (k + thread) % 2 == 0 ? small : wide;
      RgbdFrame copy = f;
      copy.timestamp_s = 0.1 * k;
      for (const Detection& d : detector.detect(copy)) out.push_back(d.pixels);
      out.emplace_back();  // frame separator
    }
    return out;
  };
  const auto alone = signature(0);
  std::vector<std::vector<std::vector<std::uint32_t>>> results(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) threads.emplace_back([&, t] { results[t] = signature(2 * t); });
  for (std::thread& t : threads) t.join();
  for (const auto& r : results) EXPECT_EQ(r, alone);
}

TEST(ColorDetector, SmallSpecksAreIgnored) {
  RgbdFrame frame = synthetic_frame();
  // A 2 x 2 red speck (removed by the opening) and a 5 x 5 red square (below the minimum area).
  auto paint = [&](int u0, int v0, int n) {
    for (int v = v0; v < v0 + n; ++v)
      for (int u = u0; u < u0 + n; ++u) {
        const std::size_t i = 3 * frame.pixel(u, v);
        frame.rgb[i] = 180, frame.rgb[i + 1] = 18, frame.rgb[i + 2] = 18;
      }
  };
  paint(5, 5, 2);
  paint(35, 5, 5);
  const std::vector<Detection> ds = ColorDetector().detect(frame);
  EXPECT_EQ(count_kind(ds, DetectionKind::kTarget), 1);
}

// Regions touching the image border keep their border pixels (the opening does not erode from
// outside the image) and are measured in full-image coordinates.
TEST(ColorDetector, RegionsAtTheImageBorder) {
  RgbdFrame frame = synthetic_frame();
  const int w = frame.intrinsics.width, h = frame.intrinsics.height;
  for (int v = h - 8; v < h; ++v) {
    for (int u = w - 6; u < w; ++u) {
      const std::size_t i = 3 * frame.pixel(u, v);
      frame.rgb[i] = 180, frame.rgb[i + 1] = 18, frame.rgb[i + 2] = 18;
    }
  }
  const std::vector<Detection> ds = ColorDetector().detect(frame);
  ASSERT_EQ(count_kind(ds, DetectionKind::kTarget), 2);
  const Detection& corner = ds[1];  // raster order: the disc's first row comes earlier
  EXPECT_EQ(corner.pixel_count, 48);
  EXPECT_EQ(corner.bbox.u_min, w - 6);
  EXPECT_EQ(corner.bbox.v_min, h - 8);
  EXPECT_EQ(corner.bbox.u_max, w - 1);
  EXPECT_EQ(corner.bbox.v_max, h - 1);
  EXPECT_NEAR(corner.centroid_px.x(), w - 3.5, 1e-9);
  EXPECT_NEAR(corner.centroid_px.y(), h - 4.5, 1e-9);
}

// The opening works only inside the boxes that the even pixels bound (one box per range, found in
// one pass): squares of both sides of the wrapping apple hue, at opposite corners and in the
// middle, and a clothing square in another corner are all found whole.
TEST(ColorDetector, CandidateBoxesCoverBothHueSidesAndTheCorners) {
  RgbdFrame frame;
  frame.intrinsics = CameraIntrinsics::from_fov(640, 480, 58.0, 45.0);
  const int w = frame.intrinsics.width, h = frame.intrinsics.height;
  frame.rgb.assign(static_cast<std::size_t>(w * h * 3), 100);  // grey: saturation 0
  frame.depth_m.assign(static_cast<std::size_t>(w * h), 2.0f);
  auto paint = [&](int u0, int v0, int n, std::array<std::uint8_t, 3> c) {
    for (int v = v0; v < v0 + n; ++v)
      for (int u = u0; u < u0 + n; ++u)
        std::copy(c.begin(), c.end(), frame.rgb.begin() + 3 * frame.pixel(u, v));
  };
  paint(1, 1, 8, {200, 20, 20});          // hue 0
  paint(w - 9, h - 9, 8, {200, 20, 60});  // hue 173: the upper side of the range 170-10
  paint(301, 201, 8, {200, 60, 20});      // hue 7
  paint(w - 27, 1, 25, {20, 160, 60});    // clothing
  const std::vector<Detection> ds = ColorDetector().detect(frame);
  ASSERT_EQ(count_kind(ds, DetectionKind::kTarget), 3);
  ASSERT_EQ(count_kind(ds, DetectionKind::kPerson), 1);
  const std::vector<std::array<int, 2>> corners = {{1, 1}, {301, 201}, {w - 9, h - 9}};
  for (std::size_t i = 0; i < 3; ++i) {  // raster order
    EXPECT_EQ(ds[i].kind, DetectionKind::kTarget);
    EXPECT_EQ(ds[i].pixel_count, 64) << i;
    EXPECT_EQ(ds[i].bbox.u_min, corners[i][0]) << i;
    EXPECT_EQ(ds[i].bbox.v_min, corners[i][1]) << i;
    EXPECT_EQ(ds[i].bbox.u_max, corners[i][0] + 7) << i;
  }
  EXPECT_EQ(ds[3].pixel_count, 625);
  EXPECT_EQ(ds[3].bbox.u_min, w - 27);
}

TEST(ColorDetector, BadInput) {
  RgbdFrame frame = synthetic_frame();
  frame.rgb.resize(10);
  EXPECT_THROW((void)ColorDetector().detect(frame), Error);
  frame = synthetic_frame();
  frame.depth_m.resize(3);
  EXPECT_THROW((void)ColorDetector().detect(frame), Error);
  ColorDetectorOptions o;
  o.target_miss_probability = 1.5;
  EXPECT_THROW(ColorDetector{o}, Error);
  o = {};
  o.target.hue_min = 200;
  EXPECT_THROW(ColorDetector{o}, Error);
}

TEST(AssignToDesk, InsideMarginAndHeight) {
  // Two desks side by side 0.1 m apart, and a higher one overlapping desk 1 in plan (a shelf).
  const std::vector<DeskSurface> desks = {
      {1, {{0, 0}, {1, 0}, {1, 1}, {0, 1}}, 0.72},
      {2, {{1.1, 0}, {2.1, 0}, {2.1, 1}, {1.1, 1}}, 0.72},
      {3, {{0.5, 0.5}, {0.5, 1.5}, {-0.5, 1.5}, {-0.5, 0.5}}, 1.10},  // clockwise
  };
  EXPECT_EQ(assign_to_desk({0.5, 0.5, 0.76}, desks), std::optional<int>(1));
  EXPECT_EQ(assign_to_desk({1.5, 0.5, 0.75}, desks), std::optional<int>(2));
  EXPECT_EQ(assign_to_desk({1.03, 0.5, 0.76}, desks), std::optional<int>(1));  // within margin
  EXPECT_EQ(assign_to_desk({1.08, 0.5, 0.76}, desks), std::optional<int>(2));  // nearer desk 2
  EXPECT_EQ(assign_to_desk({0.2, 0.8, 1.14}, desks), std::optional<int>(3));   // on the shelf
  EXPECT_EQ(assign_to_desk({0.2, 0.8, 0.76}, desks), std::optional<int>(1));
  EXPECT_EQ(assign_to_desk({0.5, -0.2, 0.76}, desks), std::nullopt);  // beside the desks
  EXPECT_EQ(assign_to_desk({0.5, 0.5, 0.30}, desks), std::nullopt);   // under the desk
  EXPECT_EQ(assign_to_desk({0.5, 0.5, 0.95}, desks), std::nullopt);   // floating above
  EXPECT_EQ(assign_to_desk({0.5, 0.5, std::nan("")}, desks), std::nullopt);
  EXPECT_EQ(assign_to_desk({0.5, 0.5, 0.76}, {}), std::nullopt);
}

}  // namespace
}  // namespace coseek::perception
