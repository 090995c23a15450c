// The contract every Detector implementation passes (docs/targets.md): detections in a
// deterministic order with the targets first, the same result from concurrent calls on one const
// detector, no crash on empty or invalid-depth frames, boxes and centroids inside the image, finite
// world points. Add an implementation to kImplementations to run it through the suite.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "coseek/core/error.hpp"
#include "coseek/perception/color_detector.hpp"
#include "coseek/perception/detector.hpp"

namespace coseek::perception {
namespace {

struct Implementation {
  std::string name;
  std::function<std::unique_ptr<Detector>()> make;
};

std::unique_ptr<Detector> color_default() { return std::make_unique<ColorDetector>(); }
std::unique_ptr<Detector> color_with_misses() {
  ColorDetectorOptions o;
  o.target_miss_probability = 0.3;
  o.person_miss_probability = 0.3;
  o.miss_seed = 11;
  o.keep_region_pixels = true;
  return std::make_unique<ColorDetector>(o);
}

const Implementation kImplementations[] = {
    {"ColorDetector", color_default},
    {"ColorDetectorWithMisses", color_with_misses},
};

constexpr int kWidth = 320;
constexpr int kHeight = 240;

// A camera 1 m above the floor looking along world +x (optical x = world -y, y = world -z).
Eigen::Isometry3d camera_in_world() {
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  return t;
}

void paint_disc(RgbdFrame& f, int cu, int cv, int radius, const std::uint8_t rgb[3],
                float depth_m) {
  for (int v = cv - radius; v <= cv + radius; ++v)
    for (int u = cu - radius; u <= cu + radius; ++u) {
      if (u < 0 || v < 0 || u >= kWidth || v >= kHeight) continue;
      if ((u - cu) * (u - cu) + (v - cv) * (v - cv) > radius * radius) continue;
      const std::size_t i = f.pixel(u, v);
      for (int k = 0; k < 3; ++k) f.rgb[3 * i + static_cast<std::size_t>(k)] = rgb[k];
      f.depth_m[i] = depth_m;
    }
}

// Grey wall at 3 m, three red apples (one cut by the image border), a green-clothed person.
RgbdFrame painted_frame(double timestamp_s, int shift_px = 0) {
  RgbdFrame f;
  f.timestamp_s = timestamp_s;
  f.intrinsics = CameraIntrinsics::from_fov(kWidth, kHeight, 58.0, 45.0);
  f.world_T_camera = camera_in_world();
  f.rgb.assign(static_cast<std::size_t>(3 * kWidth * kHeight), 128);
  f.depth_m.assign(static_cast<std::size_t>(kWidth * kHeight), 3.0f);
  const std::uint8_t red[3] = {200, 20, 20};
  const std::uint8_t green[3] = {20, 160, 60};
  paint_disc(f, 60 + shift_px, 150, 10, red, 1.8f);
  paint_disc(f, 150 + shift_px, 60, 8, red, 2.2f);
  paint_disc(f, 2, 200, 9, red, 1.5f);  // cut by the left edge
  for (int v = 60; v < 235; ++v)
    for (int u = 230 + shift_px; u < 270 + shift_px && u < kWidth; ++u) {
      const std::size_t i = f.pixel(u, v);
      for (int k = 0; k < 3; ++k) f.rgb[3 * i + static_cast<std::size_t>(k)] = green[k];
      f.depth_m[i] = 2.5f;
    }
  return f;
}

bool same(const std::vector<Detection>& a, const std::vector<Detection>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Detection& x = a[i];
    const Detection& y = b[i];
    if (x.kind != y.kind || x.bbox.u_min != y.bbox.u_min || x.bbox.v_min != y.bbox.v_min ||
        x.bbox.u_max != y.bbox.u_max || x.bbox.v_max != y.bbox.v_max ||
        x.centroid_px != y.centroid_px || x.pixel_count != y.pixel_count ||
        x.world_point.has_value() != y.world_point.has_value() ||
        (x.world_point && *x.world_point != *y.world_point) || x.confidence != y.confidence ||
        x.pixels != y.pixels)
      return false;
  }
  return true;
}

// The geometric part of the contract for one frame's detections.
void expect_well_formed(const RgbdFrame& frame, const std::vector<Detection>& ds,
                        const std::string& what) {
  bool seen_person = false;
  for (const Detection& d : ds) {
    if (d.kind == DetectionKind::kPerson) seen_person = true;
    EXPECT_FALSE(seen_person && d.kind == DetectionKind::kTarget)
        << what << ": a target after a person";
    EXPECT_GE(d.bbox.u_min, 0) << what;
    EXPECT_GE(d.bbox.v_min, 0) << what;
    EXPECT_LT(d.bbox.u_max, frame.intrinsics.width) << what;
    EXPECT_LT(d.bbox.v_max, frame.intrinsics.height) << what;
    EXPECT_LE(d.bbox.u_min, d.bbox.u_max) << what;
    EXPECT_LE(d.bbox.v_min, d.bbox.v_max) << what;
    EXPECT_GE(d.centroid_px.x(), d.bbox.u_min) << what;
    EXPECT_LE(d.centroid_px.x(), d.bbox.u_max) << what;
    EXPECT_GE(d.centroid_px.y(), d.bbox.v_min) << what;
    EXPECT_LE(d.centroid_px.y(), d.bbox.v_max) << what;
    EXPECT_GT(d.pixel_count, 0) << what;
    EXPECT_LE(d.valid_depth_pixels, d.pixel_count) << what;
    EXPECT_GE(d.confidence, 0.0) << what;
    EXPECT_LE(d.confidence, 1.0) << what;
    if (d.world_point) {
      EXPECT_TRUE(d.world_point->allFinite()) << what;
    }
    for (std::uint32_t p : d.pixels) {
      const int u = static_cast<int>(p % static_cast<std::uint32_t>(frame.intrinsics.width));
      const int v = static_cast<int>(p / static_cast<std::uint32_t>(frame.intrinsics.width));
      EXPECT_TRUE(d.bbox.contains(u, v)) << what << ": region pixel outside the box";
    }
  }
}

class DetectorContract : public ::testing::TestWithParam<Implementation> {
 protected:
  void SetUp() override { detector_ = GetParam().make(); }
  std::unique_ptr<Detector> detector_;
};

TEST_P(DetectorContract, FindsThePaintedObjectsTargetsFirstAndWellFormed) {
  // Over several frames (the miss variant drops some detections in some of them), every
  // detection is well formed and at least one frame shows targets and the person.
  int targets = 0, persons = 0;
  for (int k = 0; k < 8; ++k) {
    const RgbdFrame f = painted_frame(0.5 * k, 3 * k);
    const std::vector<Detection> ds = detector_->detect(f);
    expect_well_formed(f, ds, "frame " + std::to_string(k));
    for (const Detection& d : ds) {
      if (d.kind == DetectionKind::kTarget) ++targets;
      if (d.kind == DetectionKind::kPerson) ++persons;
      if (d.kind == DetectionKind::kTarget) {
        ASSERT_TRUE(d.world_point) << "a target on valid depth has a world point";
        // In front of the camera (world +x), at the painted depth range.
        EXPECT_GT(d.world_point->x(), 1.0);
        EXPECT_LT(d.world_point->x(), 2.5);
      }
    }
  }
  EXPECT_GT(targets, 0);
  EXPECT_GT(persons, 0);
}

TEST_P(DetectorContract, RepeatedCallsAndCallOrderGiveIdenticalResults) {
  const RgbdFrame a = painted_frame(1.0), b = painted_frame(2.0, 20);
  const std::vector<Detection> a1 = detector_->detect(a);
  const std::vector<Detection> b1 = detector_->detect(b);
  const std::vector<Detection> b2 = detector_->detect(b);
  const std::vector<Detection> a2 = detector_->detect(a);
  EXPECT_TRUE(same(a1, a2));
  EXPECT_TRUE(same(b1, b2));
  // A fresh detector (same options) agrees: no hidden state carried between calls.
  const std::unique_ptr<Detector> fresh = GetParam().make();
  EXPECT_TRUE(same(fresh->detect(b), b1));
}

TEST_P(DetectorContract, ConcurrentCallsOnOneConstDetectorMatchSequentialOnes) {
  std::vector<RgbdFrame> frames;
  for (int k = 0; k < 6; ++k) frames.push_back(painted_frame(0.25 * k, 4 * k));
  const Detector& detector = *detector_;
  std::vector<std::vector<Detection>> reference;
  for (const RgbdFrame& f : frames) reference.push_back(detector.detect(f));
  constexpr int kThreads = 2;
  constexpr int kRounds = 10;
  std::vector<int> mismatches(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int r = 0; r < kRounds; ++r) {
        // The threads walk the frames in opposite orders.
        const std::size_t k = static_cast<std::size_t>(t == 0 ? r % 6 : 5 - r % 6);
        if (!same(detector.detect(frames[k]), reference[k])) ++mismatches[t];
      }
    });
  }
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(mismatches[t], 0) << "thread " << t;
}

TEST_P(DetectorContract, InvalidDepthNeverCrashesAndGivesNoNonFinitePoint) {
  const float values[] = {0.0f, std::numeric_limits<float>::quiet_NaN(),
                          std::numeric_limits<float>::infinity(), -1.0f};
  for (float z : values) {
    RgbdFrame f = painted_frame(3.0);
    for (float& d : f.depth_m) d = z;
    const std::string what = "depth " + std::to_string(z);
    std::vector<Detection> ds;
    ASSERT_NO_THROW(ds = detector_->detect(f)) << what;
    expect_well_formed(f, ds, what);
    for (const Detection& d : ds) EXPECT_FALSE(d.world_point.has_value()) << what;
  }
  // Only half the pixels of each region carry NaN: the points stay finite.
  RgbdFrame half = painted_frame(3.5);
  for (std::size_t i = 0; i < half.depth_m.size(); i += 2)
    half.depth_m[i] = std::numeric_limits<float>::quiet_NaN();
  expect_well_formed(half, detector_->detect(half), "half NaN");
}

TEST_P(DetectorContract, EmptyAndBlankFrames) {
  // Right size, nothing to see, no depth: no detection.
  RgbdFrame blank = painted_frame(4.0);
  std::fill(blank.rgb.begin(), blank.rgb.end(), std::uint8_t{0});
  std::fill(blank.depth_m.begin(), blank.depth_m.end(), 0.0f);
  EXPECT_TRUE(detector_->detect(blank).empty());
  // No depth image at all: detections (if any) have no world point.
  RgbdFrame colour_only = painted_frame(4.5);
  colour_only.depth_m.clear();
  std::vector<Detection> ds;
  ASSERT_NO_THROW(ds = detector_->detect(colour_only));
  expect_well_formed(colour_only, ds, "colour only");
  for (const Detection& d : ds) EXPECT_FALSE(d.world_point.has_value());
  // A frame without pixels or with a wrong buffer size is bad input: coseek::Error, no crash.
  RgbdFrame empty;
  empty.intrinsics.width = 0;
  empty.intrinsics.height = 0;
  try {
    EXPECT_TRUE(detector_->detect(empty).empty());
  } catch (const Error&) {
  }
  RgbdFrame short_rgb = painted_frame(5.0);
  short_rgb.rgb.resize(10);
  EXPECT_THROW(static_cast<void>(detector_->detect(short_rgb)), Error);
}

INSTANTIATE_TEST_SUITE_P(AllDetectors, DetectorContract, ::testing::ValuesIn(kImplementations),
                         [](const ::testing::TestParamInfo<Implementation>& info) {
                           return info.param.name;
                         });

}  // namespace
}  // namespace coseek::perception
