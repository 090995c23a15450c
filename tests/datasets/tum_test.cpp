#include "coseek/datasets/tum.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "datasets/test_dirs.hpp"

namespace coseek::datasets {
namespace {
namespace fs = std::filesystem;
using perception::CameraIntrinsics;
using perception::RgbdFrame;

CameraIntrinsics small_intrinsics() {
  CameraIntrinsics k = CameraIntrinsics::from_fov(32, 24, 58.0, 45.0);
  k.min_depth_m = 0.5;
  k.max_depth_m = 3.5;
  return k;
}

Eigen::Isometry3d make_pose(double t) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = (Eigen::AngleAxisd(0.7 * t, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(-0.3 + 0.1 * t, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = Eigen::Vector3d(1.0 + 0.4 * t, -2.0 + std::sin(t), 1.0);
  return p;
}

RgbdFrame make_frame(const CameraIntrinsics& k, double t, coseek::Rng& rng) {
  RgbdFrame f;
  f.timestamp_s = t;
  f.intrinsics = k;
  f.world_T_camera = make_pose(t);
  const std::size_t n = static_cast<std::size_t>(k.width * k.height);
  f.rgb.resize(3 * n);
  f.depth_m.resize(n);
  f.labels.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) f.rgb[3 * i + c] = static_cast<std::uint8_t>(rng() & 0xff);
    // Some pixels without a reading, the rest anywhere in 0.5..5 m.
    f.depth_m[i] = (rng() % 7 == 0) ? 0.0f : static_cast<float>(0.5 + 4.5 * coseek::uniform01(rng));
    f.labels[i] = static_cast<std::uint16_t>(rng() & 0xffff);
  }
  return f;
}

TEST(TumSequence, RoundTripKeepsPosesDepthsColoursLabels) {
  const fs::path dir = test::scratch_dir("tum_round_trip");
  const CameraIntrinsics k = small_intrinsics();
  coseek::Rng rng(42);
  std::vector<RgbdFrame> frames;
  for (int i = 0; i < 6; ++i) frames.push_back(make_frame(k, 100.0 + 0.5 * i, rng));
  {
    TumWriterOptions opt;
    opt.write_labels = true;
    TumWriter writer(dir, k, opt);
    for (const auto& f : frames) writer.add_frame(f);
    mapping::LaserScan scan;
    scan.timestamp_s = 100.05;
    scan.world_T_laser = {1.25, -0.5, 0.3};
    scan.angle_min_rad = -2.0;
    scan.angle_increment_rad = 0.01;
    scan.ranges_m = {1.0f, 2.5f, std::numeric_limits<float>::infinity(),
                     std::numeric_limits<float>::quiet_NaN(), 19.12345f};
    writer.add_scan(scan);
    writer.finish();
  }
  ASSERT_TRUE(fs::exists(dir / "rgb" / (format_timestamp(100.0) + ".png")));
  const TumSequence seq = TumSequence::open(dir);
  ASSERT_TRUE(seq.has_intrinsics_file());
  EXPECT_EQ(seq.intrinsics().width, k.width);
  EXPECT_DOUBLE_EQ(seq.intrinsics().fx, k.fx);
  EXPECT_DOUBLE_EQ(seq.intrinsics().cy, k.cy);
  EXPECT_DOUBLE_EQ(seq.intrinsics().max_depth_m, k.max_depth_m);
  ASSERT_EQ(seq.size(), frames.size());
  EXPECT_EQ(seq.skipped_without_pose(), 0u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const RgbdFrame got = seq.load(i);
    const RgbdFrame& want = frames[i];
    EXPECT_NEAR(got.timestamp_s, want.timestamp_s, 1e-6);
    EXPECT_LT((got.world_T_camera.translation() - want.world_T_camera.translation()).norm(), 1e-8);
    EXPECT_LT((got.world_T_camera.linear() - want.world_T_camera.linear()).norm(), 1e-8);
    EXPECT_EQ(got.rgb, want.rgb);
    EXPECT_EQ(got.labels, want.labels);
    ASSERT_EQ(got.depth_m.size(), want.depth_m.size());
    for (std::size_t p = 0; p < want.depth_m.size(); ++p) {
      if (want.depth_m[p] == 0.0f) {
        ASSERT_EQ(got.depth_m[p], 0.0f);
      } else {
        ASSERT_NEAR(got.depth_m[p], want.depth_m[p], 1.0 / kTumDepthScale);
      }
    }
  }
  const auto scans = read_scans(seq.scans_path());
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_NEAR(scans[0].world_T_laser.x, 1.25, 1e-9);
  EXPECT_NEAR(scans[0].angle_increment_rad, 0.01, 1e-9);
  ASSERT_EQ(scans[0].ranges_m.size(), 5u);
  EXPECT_NEAR(scans[0].ranges_m[1], 2.5f, 1e-4);
  EXPECT_TRUE(std::isinf(scans[0].ranges_m[2]));
  EXPECT_TRUE(std::isnan(scans[0].ranges_m[3]));
  EXPECT_NEAR(scans[0].ranges_m[4], 19.12345f, 1e-4);
}

TEST(TumSequence, WritingTwiceGivesIdenticalBytes) {
  const CameraIntrinsics k = small_intrinsics();
  std::vector<fs::path> dirs = {test::scratch_dir("tum_bytes_a"), test::scratch_dir("tum_bytes_b")};
  for (const auto& dir : dirs) {
    coseek::Rng rng(7);
    TumWriter writer(dir, k);
    for (int i = 0; i < 3; ++i) writer.add_frame(make_frame(k, 1.0 + i / 3.0, rng));
    writer.finish();
  }
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dirs[0])) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), dirs[0]);
    EXPECT_EQ(test::file_bytes(entry.path()), test::file_bytes(dirs[1] / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 3u * 2u + 5u);  // rgb + depth images, 4 text files + intrinsics.yaml
}

// associate.py, literally: every pair, sorted by (|dt|, a, b), taken greedily.
std::vector<std::pair<std::size_t, std::size_t>> brute_force_associate(const std::vector<double>& a,
                                                                       const std::vector<double>& b,
                                                                       double max_dt) {
  std::vector<std::tuple<double, double, double, std::size_t, std::size_t>> all;
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) {
      const double dt = std::abs(a[i] - b[j]);
      if (dt < max_dt) all.emplace_back(dt, a[i], b[j], i, j);
    }
  }
  std::sort(all.begin(), all.end());
  std::vector<char> ua(a.size()), ub(b.size());
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& [dt, ta, tb, i, j] : all) {
    if (ua[i] || ub[j]) continue;
    ua[i] = ub[j] = 1;
    out.emplace_back(i, j);
  }
  std::sort(out.begin(), out.end(),
            [&](const auto& x, const auto& y) { return a[x.first] < a[y.first]; });
  return out;
}

TEST(Association, MatchesBruteForceOnJitteredStreams) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    coseek::Rng rng(seed);
    std::vector<double> rgb, depth;
    // 30 Hz streams with 0-15 ms offsets, jitter and dropped frames: many ambiguous candidates.
    for (int i = 0; i < 300; ++i) {
      if (coseek::uniform01(rng) < 0.9)
        rgb.push_back(1e9 + i / 30.0 + 0.004 * coseek::standard_normal(rng));
      if (coseek::uniform01(rng) < 0.9) {
        depth.push_back(1e9 + i / 30.0 + 0.015 * coseek::uniform01(rng) +
                        0.004 * coseek::standard_normal(rng));
      }
    }
    std::shuffle(depth.begin(), depth.end(), rng);  // index files need not be sorted
    const auto got = associate_timestamps(rgb, depth, 0.02);
    const auto want = brute_force_associate(rgb, depth, 0.02);
    ASSERT_EQ(got, want) << "seed " << seed;
    ASSERT_GT(got.size(), 200u);
    for (const auto& [i, j] : got) ASSERT_LT(std::abs(rgb[i] - depth[j]), 0.02);
  }
}

TEST(PoseInterpolation, ExactOnAnalyticTrajectory) {
  // Constant velocity and constant rotation rate about a fixed axis: linear interpolation and
  // slerp reproduce it exactly between samples.
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 1.0).normalized();
  auto truth = [&](double t) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::AngleAxisd(0.4 * t, axis).toRotationMatrix();
    p.translation() = Eigen::Vector3d(1.0 + 0.3 * t, -0.2 * t, 0.05 * t + 1.0);
    return p;
  };
  std::vector<StampedPose> samples;
  for (int i = 0; i <= 50; ++i) samples.push_back({10.0 + 0.1 * i, truth(10.0 + 0.1 * i), i + 1});
  coseek::Rng rng(3);
  for (int k = 0; k < 200; ++k) {
    const double t = 10.0 + 5.0 * coseek::uniform01(rng);
    const auto p = interpolate_pose(samples, t, 1.0);
    ASSERT_TRUE(p.has_value()) << t;
    EXPECT_LT((p->translation() - truth(t).translation()).norm(), 1e-9);
    EXPECT_LT((p->linear() - truth(t).linear()).norm(), 1e-9);
  }
  EXPECT_FALSE(interpolate_pose(samples, 9.99, 1.0).has_value());
  EXPECT_FALSE(interpolate_pose(samples, 15.01, 1.0).has_value());
  EXPECT_TRUE(interpolate_pose(samples, 15.0, 1.0).has_value());
  EXPECT_FALSE(interpolate_pose(samples, 10.05, 0.05).has_value());  // gap 0.1 s > 0.05 s
}

TEST(PoseInterpolation, CurvedTrajectoryErrorShrinksWithSampleRate) {
  auto truth = [](double t) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = (Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(0.5 * std::sin(t), Eigen::Vector3d::UnitY()))
                     .toRotationMatrix();
    p.translation() = Eigen::Vector3d(std::cos(t), std::sin(t), 0.1 * t);
    return p;
  };
  double previous = 1e9;
  for (double dt : {0.2, 0.1, 0.05}) {
    std::vector<StampedPose> samples;
    for (double t = 0; t <= 6.0 + 1e-9; t += dt) samples.push_back({t, truth(t), 0});
    double worst = 0;
    for (double t = 0.013; t < 6.0; t += 0.037) {
      const auto p = interpolate_pose(samples, t, 1.0);
      ASSERT_TRUE(p.has_value());
      worst = std::max(worst, (p->translation() - truth(t).translation()).norm());
    }
    // Chord error of a unit circle: dt^2 / 8.
    EXPECT_LT(worst, dt * dt / 8.0 * 1.05);
    EXPECT_LT(worst, previous / 3.0);
    previous = worst;
  }
}

// A sequence in the layout of the public TUM RGB-D benchmark (no intrinsics.yaml, ground truth at
// its own rate, rgb and depth offset by a few milliseconds).
fs::path write_benchmark_layout(const std::string& name) {
  const fs::path dir = test::scratch_dir(name);
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "depth");
  CameraIntrinsics k = CameraIntrinsics::from_fov(640, 480, 58, 45);
  coseek::Rng rng(5);
  std::string rgb_txt = "# color images\n# file: 'rgbd_dataset_test.bag'\n# timestamp filename\n";
  std::string depth_txt = "# depth maps\n# file: 'rgbd_dataset_test.bag'\n# timestamp filename\n";
  for (int i = 0; i < 4; ++i) {
    RgbdFrame f;
    f.intrinsics = k;
    f.rgb.assign(640 * 480 * 3, static_cast<std::uint8_t>(40 * i));
    f.depth_m.assign(640 * 480, 0.0f);
    for (std::size_t p = 0; p < f.depth_m.size(); p += 3) f.depth_m[p] = 1.0f + 0.2f * i;
    const EncodedFrame e = encode_frame(f, false);
    const double t_rgb = 1305031102.175304 + 0.5 * i;
    const double t_depth = t_rgb + 0.008 + 0.001 * i;
    test::put_file(dir / "rgb" / (format_timestamp(t_rgb) + ".png"), e.rgb_png);
    test::put_file(dir / "depth" / (format_timestamp(t_depth) + ".png"), e.depth_png);
    rgb_txt += format_timestamp(t_rgb) + " rgb/" + format_timestamp(t_rgb) + ".png\n";
    depth_txt += format_timestamp(t_depth) + " depth/" + format_timestamp(t_depth) + ".png\n";
  }
  // An rgb image with no depth partner (50 ms away from everything).
  rgb_txt += "1305031104.225304 rgb/unmatched.png\n";
  test::put_file(dir / "rgb.txt", rgb_txt);
  test::put_file(dir / "depth.txt", depth_txt);
  // Ground truth at 100 Hz starting after the first frame: the first frame has no pose.
  std::string gt =
      "# ground truth trajectory\n# file: 'rgbd_dataset_test.bag'\n"
      "# timestamp tx ty tz qx qy qz qw\n";
  for (int i = 0; i <= 200; ++i) {
    const double t = 1305031102.3 + 0.01 * i;
    char line[200];
    std::snprintf(line, sizeof(line), "%.4f %.4f 0.5000 1.2000 0.0000 0.0000 0.0000 1.0000\n", t,
                  0.1 * (t - 1305031102.3));
    gt += line;
  }
  test::put_file(dir / "groundtruth.txt", gt);
  (void)rng;
  return dir;
}

TEST(TumSequence, ReadsBenchmarkLayoutWithDefaultIntrinsics) {
  const fs::path dir = write_benchmark_layout("tum_benchmark_layout");
  const TumSequence seq = TumSequence::open(dir);
  EXPECT_FALSE(seq.has_intrinsics_file());
  EXPECT_DOUBLE_EQ(seq.intrinsics().fx, 525.0);
  EXPECT_DOUBLE_EQ(seq.intrinsics().cx, 319.5);
  EXPECT_DOUBLE_EQ(seq.intrinsics().cy, 239.5);
  EXPECT_EQ(seq.unmatched_rgb(), 1u);
  EXPECT_EQ(seq.unmatched_depth(), 0u);
  // Frame 0 (depth at t0 + 8 ms) lies before the ground truth (which starts at t0 + 125 ms):
  // skipped, not invented.
  EXPECT_EQ(seq.skipped_without_pose(), 1u);
  ASSERT_EQ(seq.size(), 3u);
  const RgbdFrame f = seq.load(0);
  const double t_depth = 1305031102.175304 + 0.5 + 0.008 + 0.001;
  EXPECT_NEAR(f.timestamp_s, t_depth, 1e-6);
  EXPECT_NEAR(f.world_T_camera.translation().x(), 0.1 * (t_depth - 1305031102.3), 1e-6);
  EXPECT_NEAR(f.world_T_camera.translation().z(), 1.2, 1e-9);
  EXPECT_EQ(f.rgb[0], 40);
  EXPECT_NEAR(f.depth_m[0], 1.2f, 1e-6);
  EXPECT_EQ(f.depth_m[1], 0.0f);

  TumReadOptions keep;
  keep.require_pose = false;
  const TumSequence all = TumSequence::open(dir, keep);
  ASSERT_EQ(all.size(), 4u);
  EXPECT_FALSE(all.frames()[0].world_T_camera.has_value());

  TumReadOptions given;
  given.intrinsics = CameraIntrinsics::from_fov(640, 480, 60, 45);
  EXPECT_DOUBLE_EQ(TumSequence::open(dir, given).intrinsics().fx, given.intrinsics->fx);
}

void expect_error(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    for (const auto& p : parts)
      EXPECT_NE(msg.find(p), std::string::npos) << msg << "\nlacks: " << p;
  }
}

TEST(TumSequence, CorruptTruncatedAndMissingImagesNameFileAndLine) {
  const fs::path dir = write_benchmark_layout("tum_bad_images");
  const TumSequence seq = TumSequence::open(dir);
  ASSERT_EQ(seq.size(), 3u);
  const fs::path rgb1 = dir / seq.frames()[0].rgb.file;
  const fs::path depth2 = dir / seq.frames()[1].depth.file;
  const fs::path rgb3 = dir / seq.frames()[2].rgb.file;
  // Corrupt: valid signature, garbage after it.
  test::put_file(rgb1, std::string("\x89PNG\r\n\x1a\n", 8) + std::string(200, 'x'));
  expect_error([&] { (void)seq.load(0); },
               {"rgb.txt:5: " + rgb1.string() + ": cannot decode PNG (corrupt or truncated)"});
  // Truncated: the first half of a valid PNG.
  const std::string full = test::file_bytes(depth2);
  test::put_file(depth2, full.substr(0, full.size() / 2));
  expect_error([&] { (void)seq.load(1); },
               {"depth.txt:6: " + depth2.string() + ": cannot decode PNG (corrupt or truncated)"});
  // Missing.
  fs::remove(rgb3);
  expect_error([&] { (void)seq.load(2); },
               {"rgb.txt:7: " + rgb3.string() + ": image file not found"});
  // Not a PNG at all.
  test::put_file(rgb3, "hello");
  expect_error([&] { (void)seq.load(2); }, {"rgb.txt:7: " + rgb3.string() + ": not a PNG image"});
}

TEST(TumSequence, BadIndexAndGroundTruthLinesNameFileAndLine) {
  {
    const fs::path dir = write_benchmark_layout("tum_bad_rgb_line");
    std::string rgb = test::file_bytes(dir / "rgb.txt");
    rgb.insert(rgb.find("1305031102.675304"), "1305031102.5\n");  // line 5: no filename
    test::put_file(dir / "rgb.txt", rgb);
    expect_error([&] { (void)TumSequence::open(dir); },
                 {(dir / "rgb.txt").string() + ":5:", "timestamp filename"});
  }
  {
    const fs::path dir = write_benchmark_layout("tum_bad_rgb_stamp");
    std::string rgb = test::file_bytes(dir / "rgb.txt");
    rgb += "12x.5 rgb/x.png\n";  // line 9
    test::put_file(dir / "rgb.txt", rgb);
    expect_error([&] { (void)TumSequence::open(dir); },
                 {(dir / "rgb.txt").string() + ":9:", "timestamp", "12x.5"});
  }
  {
    const fs::path dir = write_benchmark_layout("tum_bad_gt");
    std::string gt = test::file_bytes(dir / "groundtruth.txt");
    const auto pos = gt.find("1305031102.3100");  // line 5
    gt.insert(pos, "1305031102.3050 0.1 0.2 0.3 0 0 0\n");
    test::put_file(dir / "groundtruth.txt", gt);
    expect_error([&] { (void)TumSequence::open(dir); },
                 {(dir / "groundtruth.txt").string() + ":5:", "8 numbers"});
  }
  {
    const fs::path dir = write_benchmark_layout("tum_bad_quaternion");
    std::string gt = test::file_bytes(dir / "groundtruth.txt");
    gt += "1305031104.4 0 0 0 0 0 0 0\n";  // line 205
    test::put_file(dir / "groundtruth.txt", gt);
    expect_error([&] { (void)TumSequence::open(dir); },
                 {(dir / "groundtruth.txt").string() + ":205:", "quaternion"});
  }
  {
    const fs::path dir = write_benchmark_layout("tum_missing_depth_txt");
    fs::remove(dir / "depth.txt");
    expect_error([&] { (void)TumSequence::open(dir); },
                 {(dir / "depth.txt").string(), "not found"});
  }
  {
    const fs::path dir = write_benchmark_layout("tum_bad_intrinsics");
    test::put_file(dir / "intrinsics.yaml",
                   "width: 640\nheight: 480\nfx: 525\nfy: 525\nfocal: 3\n");
    expect_error([&] { (void)TumSequence::open(dir); },
                 {(dir / "intrinsics.yaml").string() + ":5:1:", "unknown key 'focal'"});
  }
}

TEST(Scans, BadLinesNameFileAndLine) {
  const fs::path dir = test::scratch_dir("tum_bad_scans");
  test::put_file(dir / "scans.txt",
                 "# scans\n1.0 0 0 0 0.3 -1 0.5 0.05 20 3 1.0 inf nan\n"
                 "2.0 0 0 0 0.3 -1 0.5 0.05 20 3 1.0 2.0\n");
  expect_error([&] { (void)read_scans(dir / "scans.txt"); },
               {(dir / "scans.txt").string() + ":3:", "count says 3"});
  test::put_file(dir / "scans.txt", "1.0 0 0 0 0.3 -1 0.5 0.05 20 2 1.0 -3\n");
  expect_error([&] { (void)read_scans(dir / "scans.txt"); },
               {(dir / "scans.txt").string() + ":1:", "range 1"});
}

}  // namespace
}  // namespace coseek::datasets
