#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>

#include "coseek/core/error.hpp"
#include "coseek/core/random.hpp"
#include "coseek/datasets/pcd_sequence.hpp"
#include "datasets/test_dirs.hpp"

namespace coseek::datasets {
namespace {
namespace fs = std::filesystem;

PcdCloud make_cloud(int width, int height, bool rgb, std::uint64_t seed) {
  coseek::Rng rng(seed);
  PcdCloud c;
  c.width = width;
  c.height = height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < width * height; ++i) {
    if (i % 5 == 2) {
      c.points.emplace_back(nan, nan, nan);
      ++c.nan_count;
    } else {
      c.points.emplace_back(static_cast<float>(coseek::standard_normal(rng)),
                            static_cast<float>(coseek::standard_normal(rng)),
                            static_cast<float>(0.5 + 4 * coseek::uniform01(rng)));
    }
    if (rgb) {
      c.rgb.push_back({static_cast<std::uint8_t>(rng() & 0xff),
                       static_cast<std::uint8_t>(rng() & 0xff),
                       static_cast<std::uint8_t>(rng() & 0xff)});
    }
  }
  c.world_T_sensor = Eigen::Isometry3d::Identity();
  c.world_T_sensor.linear() =
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  c.world_T_sensor.translation() = Eigen::Vector3d(12.3456789012, -3.25, 1.0);
  return c;
}

void expect_same(const PcdCloud& got, const PcdCloud& want) {
  ASSERT_EQ(got.width, want.width);
  ASSERT_EQ(got.height, want.height);
  ASSERT_EQ(got.points.size(), want.points.size());
  EXPECT_EQ(got.nan_count, want.nan_count);
  for (std::size_t i = 0; i < want.points.size(); ++i) {
    if (!want.points[i].allFinite()) {
      ASSERT_FALSE(got.points[i].allFinite()) << i;
    } else {
      ASSERT_EQ(got.points[i], want.points[i]) << i;  // floats round-trip exactly
    }
  }
  EXPECT_EQ(got.rgb, want.rgb);
  EXPECT_LT((got.world_T_sensor.translation() - want.world_T_sensor.translation()).norm(), 1e-12);
  EXPECT_LT((got.world_T_sensor.linear() - want.world_T_sensor.linear()).norm(), 1e-12);
}

TEST(Pcd, RoundTripInEveryFormat) {
  const fs::path dir = test::scratch_dir("pcd_round_trip");
  for (bool rgb : {false, true}) {
    const PcdCloud cloud = make_cloud(40, 30, rgb, rgb ? 2 : 1);
    for (PcdFormat f : {PcdFormat::kAscii, PcdFormat::kBinary, PcdFormat::kBinaryCompressed}) {
      const fs::path path =
          dir / ("cloud_" + std::to_string(static_cast<int>(f)) + (rgb ? "_rgb" : "") + ".pcd");
      write_pcd(path, cloud, f);
      SCOPED_TRACE(path.string());
      const PcdCloud back = read_pcd(path);
      expect_same(back, cloud);
      EXPECT_TRUE(back.organized());
      EXPECT_EQ(back.valid_points().size(), cloud.points.size() - cloud.nan_count);
    }
  }
}

TEST(PcdSequence, RoundTripWithIndex) {
  const fs::path dir = test::scratch_dir("pcd_sequence");
  std::vector<PcdCloud> clouds;
  {
    PcdSequenceWriter writer(dir);
    for (int i = 0; i < 3; ++i) {
      clouds.push_back(make_cloud(10 + i, 1, i == 1, 10 + i));
      clouds.back().world_T_sensor.translation().x() += i;
      writer.add(5.0 + 0.25 * i, clouds.back());
    }
    writer.finish();
  }
  const PcdSequence seq = PcdSequence::open(dir);
  ASSERT_EQ(seq.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(seq.entries()[i].timestamp_s, 5.0 + 0.25 * i, 1e-9);
    const PcdCloud c = seq.load(i);
    EXPECT_FALSE(c.organized());
    expect_same(c, clouds[i]);
  }
  // A broken cloud names its file and the index line.
  test::put_file(dir / seq.entries()[2].file, "");
  try {
    (void)seq.load(2);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("empty file"), std::string::npos) << msg;
    EXPECT_NE(msg.find("index.txt:5: " + (dir / seq.entries()[2].file).string() + ": empty file"),
              std::string::npos)
        << msg;
  }
}

fs::path real_data_dir() {
  const char* env = std::getenv("COSEEK_REAL_DATA");
  return env && *env ? fs::path(env) : fs::path(COSEEK_REAL_DATA_DEFAULT);
}

TEST(Pcd, ReadsRealCaptures) {
  const fs::path dir = real_data_dir();
  if (!fs::exists(dir / "office1.pcd")) {
    GTEST_SKIP() << "real captures not found in " << dir
                 << " (set COSEEK_REAL_DATA to the folder holding office1.pcd)";
  }
  struct Expect {
    const char* file;
    std::size_t valid;
    double min_depth_m, max_depth_m;
  };
  // Figures from the folder's README.md.
  for (const Expect& e : {Expect{"office1.pcd", 254456, 1.83, 5.36},
                          Expect{"table_scene_mug_stereo_textured.pcd", 209280, 0.69, 2.59}}) {
    SCOPED_TRACE(e.file);
    const PcdCloud c = read_pcd(dir / e.file);
    EXPECT_EQ(c.width, 640);
    EXPECT_EQ(c.height, 480);
    EXPECT_TRUE(c.organized());
    EXPECT_TRUE(c.has_rgb());
    EXPECT_EQ(c.valid_count(), e.valid);
    EXPECT_EQ(c.nan_count, 640u * 480u - e.valid);
    // Both files say "VIEWPOINT 0 0 0 0 1 0 0": in PCL's order (tx ty tz qw qx qy qz) that is
    // a half turn about x, not the identity; we report what the file says.
    EXPECT_LT(c.world_T_sensor.translation().norm(), 1e-12);
    const Eigen::Matrix3d half_turn_x = Eigen::Vector3d(1, -1, -1).asDiagonal();
    EXPECT_LT((c.world_T_sensor.linear() - half_turn_x).norm(), 1e-12) << c.world_T_sensor.matrix();
    float lo = 1e9f, hi = 0;
    for (const auto& p : c.valid_points()) {
      lo = std::min(lo, p.z());
      hi = std::max(hi, p.z());
    }
    EXPECT_NEAR(lo, e.min_depth_m, 0.01);
    EXPECT_NEAR(hi, e.max_depth_m, 0.01);
  }
}

void expect_error(const fs::path& path, const std::vector<std::string>& parts) {
  try {
    (void)read_pcd(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const Error& e) {
    const std::string msg = e.what();
    for (const auto& p : parts)
      EXPECT_NE(msg.find(p), std::string::npos) << msg << "\nlacks: " << p;
  }
}

TEST(Pcd, BadFilesGiveErrorsNamingTheFile) {
  const fs::path dir = test::scratch_dir("pcd_bad");
  const PcdCloud cloud = make_cloud(20, 10, true, 9);
  for (PcdFormat f : {PcdFormat::kAscii, PcdFormat::kBinary, PcdFormat::kBinaryCompressed}) {
    const fs::path good = dir / "good.pcd";
    write_pcd(good, cloud, f);
    const std::string bytes = test::file_bytes(good);
    const fs::path cut = dir / ("truncated_" + std::to_string(static_cast<int>(f)) + ".pcd");
    test::put_file(cut, bytes.substr(0, bytes.size() - 300));
    expect_error(cut, {cut.string(), "truncated"});
  }
  const fs::path empty = dir / "empty.pcd";
  test::put_file(empty, "");
  expect_error(empty, {empty.string(), "empty file"});
  expect_error(dir / "missing.pcd", {(dir / "missing.pcd").string(), "not found"});

  const std::string head =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
      "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n";
  const fs::path bad_size = dir / "bad_size.pcd";
  test::put_file(bad_size, head);
  expect_error(bad_size, {bad_size.string() + ":4:", "SIZE"});

  std::string bad = head;
  bad.replace(bad.find("SIZE 4 4"), 8, "SIZE 4 4 4");
  bad.replace(bad.find("POINTS 1"), 8, "POINTS 7");
  const fs::path bad_points = dir / "bad_points.pcd";
  test::put_file(bad_points, bad);
  expect_error(bad_points, {bad_points.string() + ":10:", "POINTS 7"});

  const fs::path no_data = dir / "no_data.pcd";
  test::put_file(no_data, "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\n");
  expect_error(no_data, {no_data.string(), "no DATA line"});

  const fs::path unknown = dir / "unknown.pcd";
  test::put_file(unknown, "VERSION 0.7\nFIELDS x y z\nSIZ 4 4 4\n");
  expect_error(unknown, {unknown.string() + ":3:", "unknown header entry 'SIZ'"});

  const fs::path no_z = dir / "no_z.pcd";
  test::put_file(no_z,
                 "FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n");
  expect_error(no_z, {no_z.string() + ":1:", "no field 'z'"});

  // ASCII values are numbers of their field's type, named by line and column; nan is a value.
  std::string ascii = head;
  ascii.replace(ascii.find("SIZE 4 4"), 8, "SIZE 4 4 4");
  const std::string body = "1 2 3\n";
  ascii.replace(ascii.find(body), body.size(), "1.0 banana 2.0\n");
  const fs::path banana = dir / "banana.pcd";
  test::put_file(banana, ascii);
  expect_error(banana, {banana.string() + ":11:5:", "field y must be a number, got 'banana'"});
  ascii.replace(ascii.find("1.0 banana 2.0"), 14, "nan nan nan");
  const fs::path nans = dir / "nans.pcd";
  test::put_file(nans, ascii);
  EXPECT_EQ(read_pcd(nans).points.size(), 1u);
  const fs::path negative = dir / "negative.pcd";
  test::put_file(negative,
                 "FIELDS x y z n\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                 "POINTS 1\nDATA ascii\n1 2 3 -4\n");
  expect_error(negative, {negative.string() + ":9:7:", "field n must be a non-negative integer"});
}

}  // namespace
}  // namespace coseek::datasets
