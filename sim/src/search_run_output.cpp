// The files of a search run: metrics.json, timing.json, events.jsonl, trajectories.csv,
// config.yaml, the robot's final maps and paths.png (thesis Figures 5.5-5.8).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/mapping/map_io.hpp"
#include "coseek/mapping/voxel_map.hpp"
#include "coseek/sim/search_run.hpp"

namespace coseek::sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

void write_text(const fs::path& path, const std::string& text) {
  write_file_atomically(path, [&](std::ostream& os) { os << text; });
}

std::string timing_json(const RunTiming& t) {
  json j;
  j["wall_s"] = t.wall_s;
  j["real_time_factor"] = t.real_time_factor;
  json stages;
  for (const auto& [name, s] : t.stage_s) stages[name] = s;
  j["stage_s"] = stages;
  std::vector<double> d = t.decision_wall_ms;
  std::sort(d.begin(), d.end());
  j["decisions"] = d.size();
  j["decision_wall_ms_median"] = d.empty() ? 0.0 : d[d.size() / 2];
  j["decision_wall_ms_max"] = d.empty() ? 0.0 : d.back();
  return j.dump(2) + "\n";
}

std::string fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string trajectories_csv(const std::vector<TrajectoryRow>& rows) {
  std::string out =
      "time_s,robot_x_m,robot_y_m,robot_yaw_rad,pan_rad,tilt_rad,person_x_m,person_y_m,"
      "person_yaw_rad,robot_activity,person_activity\n";
  for (const TrajectoryRow& r : rows) {
    out += fmt(r.time_s, 2) + "," + fmt(r.robot.x, 4) + "," + fmt(r.robot.y, 4) + "," +
           fmt(r.robot.yaw, 4) + "," + fmt(r.pan_rad, 4) + "," + fmt(r.tilt_rad, 4) + "," +
           fmt(r.person.x, 4) + "," + fmt(r.person.y, 4) + "," + fmt(r.person.yaw, 4) + "," +
           robot::to_string(r.robot_activity) + std::string(",") + r.person_activity + "\n";
  }
  return out;
}

std::string desks_json(const std::vector<perception::Desk>& desks) {
  json out;
  out["desks"] = json::array();
  for (const perception::Desk& d : desks) {
    json polygon = json::array();
    for (const Eigen::Vector2d& p : d.polygon) polygon.push_back({p.x(), p.y()});
    out["desks"].push_back({{"id", d.id},
                            {"polygon", polygon},
                            {"top_height_m", d.top_height_m},
                            {"area_m2", d.area_m2},
                            {"confidence", d.confidence}});
  }
  return out.dump(2) + "\n";
}

// paths.png: the robot's final LabelMap under the scene's true desks (coloured by who searched
// them, duplicates crossed), the robot's and the person's paths and the apples.
void write_paths_png(const fs::path& path, const Scene& scene, const RunResult& result,
                     const robot::RobotAgent* robot) {
  const Eigen::Vector2d lo = scene.min_corner() - Eigen::Vector2d(0.5, 0.5);
  const Eigen::Vector2d hi = scene.max_corner() + Eigen::Vector2d(0.5, 0.5);
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const double ppm = std::clamp(900.0 / extent, 10.0, 80.0);  // pixels per metre
  const int w = static_cast<int>(std::ceil((hi.x() - lo.x()) * ppm));
  const int h = static_cast<int>(std::ceil((hi.y() - lo.y()) * ppm));
  const int legend_w = 260;
  cv::Mat img(h, w + legend_w, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - lo.x()) * ppm)),
                     static_cast<int>(std::lround((hi.y() - p.y()) * ppm)));
  };
  const auto bgr = [](int r, int g, int b) { return cv::Scalar(b, g, r); };

  // Base: the robot's map (unknown grey outside it).
  cv::Mat base(h, w, CV_8UC3, bgr(150, 150, 150));
  if (robot) {
    mapping::LabelMapRenderOptions ro;
    ro.pixels_per_cell = 1;
    ro.legend = false;
    ro.desk_labels = false;
    const mapping::LabelMap& lm = robot->label_map();
    const mapping::RgbImage map_img = mapping::render_label_map(lm, ro);
    const geometry::Grid2& g = lm.grid();
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const Eigen::Vector2d p(lo.x() + (x + 0.5) / ppm, hi.y() - (y + 0.5) / ppm);
        const auto c = g.cell_in_grid(p);
        if (!c) continue;
        const mapping::Rgb8 col = map_img.at(c->x, g.height - 1 - c->y);
        base.at<cv::Vec3b>(y, x) = cv::Vec3b(col.b, col.g, col.r);
      }
    }
  }
  base.copyTo(img(cv::Rect(0, 0, w, h)));

  // True walls (thin outlines) for orientation.
  for (const Wall& wall : scene.walls) {
    cv::line(img, px(wall.from), px(wall.to), bgr(40, 40, 40),
             std::max(1, static_cast<int>(wall.thickness_m * ppm)));
  }

  // Desks by who searched them.
  std::set<int> by_robot(result.robot_searched_desks.begin(), result.robot_searched_desks.end());
  std::set<int> by_person(result.person_searched_desks.begin(), result.person_searched_desks.end());
  std::map<int, int> duplicates;
  for (const int d : result.duplicate_desks) ++duplicates[d];
  const cv::Scalar c_robot = bgr(30, 90, 230), c_person = bgr(240, 140, 20),
                   c_both = bgr(150, 60, 200), c_none = bgr(120, 120, 120), c_dup = bgr(220, 0, 0);
  for (const Desk& d : scene.desks) {
    std::vector<cv::Point> poly;
    for (const Eigen::Vector2d& c : d.corners()) poly.push_back(px(c));
    const bool r = by_robot.count(d.id) > 0, p = by_person.count(d.id) > 0;
    const cv::Scalar col = r && p ? c_both : r ? c_robot : p ? c_person : c_none;
    std::vector<std::vector<cv::Point>> polys{poly};
    if (r || p) {
      cv::Mat overlay = img.clone();
      cv::fillPoly(overlay, polys, col);
      cv::addWeighted(overlay, 0.45, img, 0.55, 0.0, img);
    }
    cv::polylines(img, polys, true, col, 2);
    const cv::Point centre = px(d.center);
    cv::putText(img, std::to_string(d.id), centre + cv::Point(-6, 5), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                bgr(0, 0, 0), 1, cv::LINE_AA);
    if (duplicates.count(d.id)) {
      const int k = static_cast<int>(0.25 * ppm);
      cv::line(img, centre + cv::Point(-k, -k), centre + cv::Point(k, k), c_dup, 2, cv::LINE_AA);
      cv::line(img, centre + cv::Point(-k, k), centre + cv::Point(k, -k), c_dup, 2, cv::LINE_AA);
    }
  }

  // Paths.
  std::vector<cv::Point> rp, pp;
  for (const TrajectoryRow& row : result.trajectory) {
    rp.push_back(px(row.robot.position()));
    pp.push_back(px(row.person.position()));
  }
  const cv::Scalar c_robot_path = bgr(0, 60, 220), c_person_path = bgr(220, 0, 0);
  if (rp.size() > 1) cv::polylines(img, rp, false, c_robot_path, 2, cv::LINE_AA);
  if (pp.size() > 1) cv::polylines(img, pp, false, c_person_path, 2, cv::LINE_AA);
  if (!rp.empty()) {
    cv::circle(img, rp.front(), 6, c_robot_path, cv::FILLED, cv::LINE_AA);
    cv::circle(img, pp.front(), 6, c_person_path, cv::FILLED, cv::LINE_AA);
  }

  // Apples: filled when found.
  std::set<int> found_targets;
  for (const std::string& line : result.events.lines()) {
    if (line.find("\"target-found\"") == std::string::npos) continue;
    const json j = json::parse(line);
    found_targets.insert(j.at("target").get<int>());
  }
  for (std::size_t i = 0; i < result.targets.size(); ++i) {
    const cv::Point c = px(result.targets[i].center.head<2>());
    const bool f = found_targets.count(static_cast<int>(i)) > 0;
    cv::circle(img, c, 6, bgr(0, 160, 0), f ? cv::FILLED : 2, cv::LINE_AA);
  }

  // Legend.
  const int lx = w + 12;
  int ly = 24;
  const RunMetrics& m = result.metrics;
  const auto text = [&](const std::string& s, const cv::Scalar& col) {
    cv::putText(img, s, cv::Point(lx, ly), cv::FONT_HERSHEY_SIMPLEX, 0.45, col, 1, cv::LINE_AA);
    ly += 20;
  };
  text(scene.name + ", " + to_string(m.condition) + ", seed " + std::to_string(m.seed),
       bgr(0, 0, 0));
  text("time " + fmt(m.time_s, 1) + " s" + (m.completed ? "" : " (not completed)"), bgr(0, 0, 0));
  text("duplicates " + std::to_string(m.duplicate_searches), bgr(0, 0, 0));
  text("distance " + fmt(m.total_distance_m, 1) + " m", bgr(0, 0, 0));
  text("questions r->p " + std::to_string(m.questions_robot_to_human) + ", p->r " +
           std::to_string(m.questions_human_to_robot),
       bgr(0, 0, 0));
  ly += 10;
  const auto swatch = [&](const cv::Scalar& col, const std::string& s) {
    cv::rectangle(img, cv::Rect(lx, ly - 11, 22, 12), col, cv::FILLED);
    cv::putText(img, s, cv::Point(lx + 30, ly), cv::FONT_HERSHEY_SIMPLEX, 0.45, bgr(0, 0, 0), 1,
                cv::LINE_AA);
    ly += 20;
  };
  swatch(c_robot_path, "robot path");
  swatch(c_person_path, "person path");
  swatch(c_robot, "desk searched by robot");
  swatch(c_person, "desk searched by person");
  swatch(c_both, "desk searched by both");
  swatch(c_none, "desk not searched");
  swatch(c_dup, "X: duplicate search");
  swatch(bgr(0, 160, 0), "apple (filled: found)");
  swatch(bgr(150, 150, 150), "unknown in robot map");

  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw Error::in_file(path.string(), "PNG encoding failed");
  write_bytes_atomically(path, std::string(png.begin(), png.end()));
}

}  // namespace

void write_run_outputs(const fs::path& dir, const Scene& scene, const RunOptions& options,
                       const RunResult& result, const robot::RobotAgent* robot) {
  StagedDirectory staged(dir);
  const fs::path& out = staged.staging_path();
  write_text(out / "metrics.json", metrics_to_json(result.metrics));
  write_text(out / "timing.json", timing_json(result.timing));
  write_text(out / "events.jsonl", result.events.text());
  write_text(out / "trajectories.csv", trajectories_csv(result.trajectory));
  {
    std::string cfg = "# effective options of this run: coseek run --config config.yaml\n";
    cfg += "# condition: " + std::string(to_string(options.condition)) +
           ", seed: " + std::to_string(options.seed) + ", scene: " + scene.name + "\n";
    cfg += run_options_to_yaml(options);
    write_text(out / "config.yaml", cfg);
  }
  if (robot) {
    mapping::write_map(out / "occupancy.yaml", robot->occupancy().to_map_file());
    robot->voxel_map().save(out / "octomap.bt");
    write_text(out / "desks.json", desks_json(robot->desks()));
    mapping::write_label_map_png(out / "labelmap.png", robot->label_map());
  }
  write_paths_png(out / "paths.png", scene, result, robot);
  staged.commit();
}

}  // namespace coseek::sim
