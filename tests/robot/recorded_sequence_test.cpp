// The robot's autonomy on recorded data, as behind a real robot's drivers: the frames and laser
// scans of a `coseek record` sequence of the shipped office are replayed through RobotSensors,
// with the recorded poses as the localised base. This suite does not link the simulator: the
// sequence is recorded by the coseek executable, and checked against its scene_truth.json.
#include "coseek/robot/robot_agent.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "coseek/datasets/detection_eval.hpp"
#include "coseek/datasets/scene_truth.hpp"
#include "coseek/datasets/tum.hpp"
#include "coseek/geometry/pointing.hpp"
#include "datasets/test_dirs.hpp"
#include "support/run_coseek.hpp"

namespace coseek::robot {
namespace {

namespace fs = std::filesystem;

// The office tour, noise-free RGB-D at 2 Hz and laser at 10 Hz (the robot's own rates), recorded
// once for the suite.
const fs::path& office_tour() {
  static const fs::path dir = [] {
    const fs::path out = test::scratch_dir("robot_recorded") / "office_tour";
    const test::CliRun r =
        test::run_coseek("-q record --scene office --tour --no-noise --out " + out.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return out;
  }();
  return dir;
}

// Every call returns the latest recorded scan or frame at or before the robot's time; the base is
// where the latest scan was taken.
class ReplaySensors final : public RobotSensors {
 public:
  explicit ReplaySensors(const fs::path& dir)
      : sequence_(datasets::TumSequence::open(dir)),
        scans_(datasets::read_scans(sequence_.scans_path())) {
    std::stable_sort(scans_.begin(), scans_.end(),
                     [](const auto& a, const auto& b) { return a.timestamp_s < b.timestamp_s; });
  }

  [[nodiscard]] double end_s() const {
    double end = scans_.empty() ? 0.0 : scans_.back().timestamp_s;
    if (sequence_.size() > 0) end = std::max(end, sequence_.frames().back().depth.timestamp_s);
    return end;
  }
  [[nodiscard]] std::size_t scans_given() const { return scans_given_.size(); }
  [[nodiscard]] std::size_t frames_given() const { return frames_given_.size(); }
  [[nodiscard]] std::size_t scans_recorded() const { return scans_.size(); }
  [[nodiscard]] std::size_t frames_recorded() const { return sequence_.size(); }

  std::optional<geometry::Pose2> base_pose(double time_s) override {
    const std::size_t i = latest_scan(time_s);
    if (i >= scans_.size()) return std::nullopt;
    return scans_[i].world_T_laser;
  }
  mapping::LaserScan scan(const geometry::Pose2& /*base*/, double time_s) override {
    const std::size_t i = std::min(latest_scan(time_s), scans_.size() - 1);
    scans_given_.insert(i);
    return scans_[i];
  }
  const perception::RgbdFrame& rgbd(const geometry::Pose2& /*base*/, double /*pan_rad*/,
                                    double /*tilt_rad*/, double time_s) override {
    std::size_t i = 0;
    while (i + 1 < sequence_.size() && sequence_.frames()[i + 1].depth.timestamp_s <= time_s + 1e-6)
      ++i;
    if (!loaded_ || *loaded_ != i) {
      frame_ = sequence_.load(i);
      loaded_ = i;
    }
    frames_given_.insert(i);
    return frame_;
  }

 private:
  [[nodiscard]] std::size_t latest_scan(double time_s) const {
    std::size_t i = scans_.size();
    for (std::size_t k = 0; k < scans_.size() && scans_[k].timestamp_s <= time_s + 1e-6; ++k) i = k;
    return i;
  }

  datasets::TumSequence sequence_;
  std::vector<mapping::LaserScan> scans_;
  perception::RgbdFrame frame_;
  std::optional<std::size_t> loaded_;
  std::set<std::size_t> scans_given_, frames_given_;
};

struct Replay {
  std::vector<perception::Desk> desks;
  std::vector<RobotSearchedDesk> searched;
  std::size_t scans_given = 0, frames_given = 0, scans_recorded = 0, frames_recorded = 0;
};

Replay replay_office_tour() {
  ReplaySensors sensors(office_tour());
  RobotAgent robot(geometry::Pose2{}, Condition::kNone, RobotOptions{}, 7, nullptr);
  Replay out;
  const double end_s = sensors.end_s();
  for (int k = 0; 0.1 * k <= end_s + 1e-9; ++k) {
    const RobotStepResult r = robot.step(0.1 * k, 0.1, sensors);
    out.searched.insert(out.searched.end(), r.searched_desks.begin(), r.searched_desks.end());
  }
  out.desks = robot.desks();
  out.scans_given = sensors.scans_given();
  out.frames_given = sensors.frames_given();
  out.scans_recorded = sensors.scans_recorded();
  out.frames_recorded = sensors.frames_recorded();
  return out;
}

// One test: each test runs in its own process, and the recording and replay take most of it.
TEST(RecordedSequence, TheRobotMapsTheOfficeDetectsItsDesksAndCountsEachSearchOnce) {
  const Replay r = replay_office_tour();
  const datasets::SceneTruth truth = datasets::read_scene_truth(office_tour() / "scene_truth.json");
  ASSERT_FALSE(truth.desks.empty());
  // Every recorded scan and frame reached the robot (at its own rates, which the recording has).
  EXPECT_EQ(r.scans_given, r.scans_recorded);
  EXPECT_EQ(r.frames_given, r.frames_recorded);
  // Its desks are the scene's: every one of them detected (IoU >= 0.5), nothing else.
  const datasets::DeskEvaluation e = datasets::evaluate_desks(r.desks, truth);
  EXPECT_EQ(e.recall(), 1.0) << e.matches.size() << " of " << e.truth_desks;
  EXPECT_EQ(e.precision(), 1.0) << e.detected_desks << " detected";
  EXPECT_LT(e.mean_centroid_error_m(), 0.1);

  // Every desk it counts searched is a true desk, and none twice. The tour looks at every desk from
  // above: most of them are seen whole.
  EXPECT_GE(2 * r.searched.size(), truth.desks.size());
  std::set<int> robot_ids, truth_ids;
  for (const RobotSearchedDesk& s : r.searched) {
    EXPECT_TRUE(robot_ids.insert(s.robot_desk_id).second) << "desk " << s.robot_desk_id;
    std::optional<int> on;
    for (const datasets::DeskTruth& d : truth.desks)
      if (geometry::point_in_polygon(d.polygon, s.centre_m)) on = d.id;
    ASSERT_TRUE(on.has_value()) << s.centre_m.transpose();
    EXPECT_TRUE(truth_ids.insert(*on).second) << "true desk " << *on << " searched twice";
  }
}

}  // namespace
}  // namespace coseek::robot
