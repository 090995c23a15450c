// desks.json and the overlay picture of a tabletop detection (nlohmann-json, OpenCV; no PCL).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "coseek/core/error.hpp"
#include "coseek/perception/tabletop.hpp"

namespace coseek::perception {

namespace {

using nlohmann::json;

// Rounded to a decimal step (1e-4, 1e-6, 0.01): k / 10^n is the nearest double, printed short.
double round_to(double v, double step) {
  const double inv = std::round(1.0 / step);
  return std::round(v * inv) / inv;
}
double mm(double v) { return round_to(v, 1e-4); }

json vec(const Eigen::Vector3d& v, double step = 1e-4) {
  return json::array({round_to(v.x(), step), round_to(v.y(), step), round_to(v.z(), step)});
}
json plane_json(const Eigen::Vector4d& p) {
  return json::array(
      {round_to(p[0], 1e-6), round_to(p[1], 1e-6), round_to(p[2], 1e-6), round_to(p[3], 1e-4)});
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}

}  // namespace

std::string tabletops_to_json(const TabletopResult& r, const std::string& source_name) {
  json j;
  j["source"] = source_name;
  j["frame"] = r.frame;
  j["up"] = vec(r.up_sensor, 1e-6);
  j["up_source"] = r.up_source;
  if (r.floor_plane_sensor) {
    j["floor"] = {{"plane", plane_json(*r.floor_plane_sensor)},
                  {"camera_height_m", mm(*r.camera_height_m)}};
  } else {
    j["floor"] = nullptr;
    j["floor_reason"] = r.floor_reason;
  }
  json m = json::array();
  for (int row = 0; row < 4; ++row) {
    json rj = json::array();
    for (int col = 0; col < 4; ++col)
      rj.push_back(round_to(r.floor_T_sensor.matrix()(row, col), 1e-6));
    m.push_back(rj);
  }
  j["floor_T_sensor"] = m;
  j["points"] = {
      {"input", r.points_in}, {"nonfinite", r.points_nonfinite}, {"used", r.points_used}};
  json planes = json::array();
  for (const auto& p : r.planes) {
    json pj = {{"plane", plane_json(p.plane_sensor)},
               {"inliers", p.inliers},
               {"normal_to_up_deg", round_to(p.normal_to_up_deg, 0.01)},
               {"role", p.role}};
    pj["height_m"] = p.height_m ? json(mm(*p.height_m)) : json(nullptr);
    planes.push_back(pj);
  }
  j["planes"] = planes;
  json desks = json::array();
  for (const auto& t : r.tables) {
    json d;
    d["id"] = t.id;
    json poly = json::array();
    for (const auto& v : t.polygon_floor) poly.push_back({mm(v.x()), mm(v.y())});
    d["polygon"] = poly;
    json poly_s = json::array();
    for (const auto& v : t.polygon_sensor) poly_s.push_back(vec(v));
    d["polygon_sensor"] = poly_s;
    d["top_height_m"] = t.top_height_m ? json(mm(*t.top_height_m)) : json(nullptr);
    if (!t.top_height_m) d["top_height_reason"] = t.top_height_reason;
    d["height_above_reference_m"] = mm(t.height_above_reference_m);
    d["area_m2"] = mm(t.area_m2);
    d["plane"] = plane_json(t.plane_sensor);
    d["tilt_deg"] = round_to(t.tilt_deg, 0.01);
    d["inliers"] = t.inliers;
    json objects = json::array();
    for (const auto& o : t.objects) {
      objects.push_back({{"id", o.id},
                         {"centroid", vec(o.centroid_floor)},
                         {"centroid_sensor", vec(o.centroid_sensor)},
                         {"bbox_min", vec(o.min_floor)},
                         {"bbox_max", vec(o.max_floor)},
                         {"height_m", mm(o.height_m)},
                         {"points", o.point_count}});
    }
    d["objects"] = objects;
    desks.push_back(d);
  }
  j["desks"] = desks;
  j["reasons"] = r.reasons;
  return j.dump(2) + "\n";
}

namespace {

const cv::Vec3b kFloorBgr(255, 140, 40);
const cv::Vec3b kTableBgr(60, 200, 60);
cv::Vec3b object_bgr(int k) {
  static const cv::Vec3b kColors[] = {{40, 40, 230}, {0, 170, 255}, {230, 60, 200},
                                      {0, 230, 230}, {200, 120, 0}, {120, 0, 200}};
  return kColors[k % 6];
}

cv::Vec3b blend(const cv::Vec3b& a, const cv::Vec3b& b, double t) {
  cv::Vec3b o;
  for (int c = 0; c < 3; ++c) o[c] = static_cast<uchar>(std::lround((1 - t) * a[c] + t * b[c]));
  return o;
}

void outline(cv::Mat& image, const cv::Mat& mask, const cv::Scalar& color, int thickness) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(image, contours, -1, color, thickness);
}

std::string table_caption(const Tabletop& t) {
  std::string s = "desk " + std::to_string(t.id);
  s += t.top_height_m ? fmt(" h=%.2f m", *t.top_height_m) : std::string(" h=?");
  s += fmt(" %.2f m2", t.area_m2);
  s += " " + std::to_string(t.objects.size()) + " obj";
  return s;
}

std::string encode(const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) throw std::runtime_error("PNG encoding failed");
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

std::string render_tabletop_overlay_png(const Cloud& cloud, bool organized, int width, int height,
                                        const TabletopResult& r) {
  const bool labelled = r.labels.size() == cloud.size();
  if (organized &&
      static_cast<std::size_t>(width) * static_cast<std::size_t>(height) == cloud.size()) {
    cv::Mat image(height, width, CV_8UC3, cv::Scalar(0, 0, 0));
    cv::Mat table_mask = cv::Mat::zeros(height, width, CV_8UC1);
    std::vector<cv::Mat> object_masks;
    for (const auto& t : r.tables)
      for (std::size_t k = 0; k < t.objects.size(); ++k)
        object_masks.push_back(cv::Mat::zeros(height, width, CV_8UC1));
    std::vector<int> object_base;
    int base = 0;
    for (const auto& t : r.tables) {
      object_base.push_back(base);
      base += static_cast<int>(t.objects.size());
    }
    for (int v = 0; v < height; ++v) {
      for (int u = 0; u < width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * width + u;
        cv::Vec3b px(60, 60, 60);
        if (!cloud.points[i].allFinite()) {
          px = cv::Vec3b(0, 0, 0);
        } else if (cloud.has_colors()) {
          px = cv::Vec3b(cloud.colors[i][2], cloud.colors[i][1], cloud.colors[i][0]);
        }
        if (labelled) {
          const PointLabel& l = r.labels[i];
          if (l.kind == PointKind::kFloor) {
            px = blend(px, kFloorBgr, 0.35);
          } else if (l.kind == PointKind::kTable) {
            px = blend(px, kTableBgr, 0.5);
            table_mask.at<uchar>(v, u) = 255;
          } else if (l.kind == PointKind::kObject) {
            const int k = object_base[l.table] + l.object;
            px = blend(px, object_bgr(k), 0.6);
            object_masks[k].at<uchar>(v, u) = 255;
          }
        }
        image.at<cv::Vec3b>(v, u) = px;
      }
    }
    outline(image, table_mask, cv::Scalar(kTableBgr), 2);
    for (std::size_t k = 0; k < object_masks.size(); ++k)
      outline(image, object_masks[k], cv::Scalar(object_bgr(static_cast<int>(k))), 2);
    int y = 20;
    for (const auto& t : r.tables) {
      cv::putText(image, table_caption(t), cv::Point(8, y), cv::FONT_HERSHEY_SIMPLEX, 0.55,
                  cv::Scalar(255, 255, 255), 2);
      y += 22;
    }
    if (r.tables.empty())
      cv::putText(image, "no table", cv::Point(8, y), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                  cv::Scalar(255, 255, 255), 2);
    return encode(image);
  }

  // Top-down plot in the floor frame (x forward = up in the picture, y left = left).
  const int size_px = 800;
  const int margin_px = 30;
  double min_x = std::numeric_limits<double>::infinity();
  double max_x = -min_x;
  double min_y = min_x;
  double max_y = -min_x;
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(cloud.size());
  for (const auto& p : cloud.points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d q = r.floor_T_sensor * p.cast<double>();
    pts.push_back(q);
    min_x = std::min(min_x, q.x());
    max_x = std::max(max_x, q.x());
    min_y = std::min(min_y, q.y());
    max_y = std::max(max_y, q.y());
  }
  if (pts.empty()) min_x = max_x = min_y = max_y = 0.0;
  const double span = std::max({max_x - min_x, max_y - min_y, 0.5});
  const double scale = (size_px - 2 * margin_px) / span;
  auto pixel = [&](double x, double y) {
    // picture column from -y (left of the camera is left), row from -x (forward is up)
    return cv::Point(static_cast<int>(std::lround(margin_px + (max_y - y) * scale)),
                     static_cast<int>(std::lround(margin_px + (max_x - x) * scale)));
  };
  cv::Mat image(size_px, size_px, CV_8UC3, cv::Scalar(255, 255, 255));
  std::size_t n = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.points[i].allFinite()) continue;
    const Eigen::Vector3d& q = pts[n++];
    cv::Vec3b c(170, 170, 170);
    if (labelled) {
      const PointLabel& l = r.labels[i];
      if (l.kind == PointKind::kFloor) c = blend(c, kFloorBgr, 0.5);
      if (l.kind == PointKind::kTable) c = kTableBgr;
      if (l.kind == PointKind::kObject) c = object_bgr(l.object);
    }
    const cv::Point px = pixel(q.x(), q.y());
    if (px.x >= 0 && px.y >= 0 && px.x < size_px && px.y < size_px) image.at<cv::Vec3b>(px) = c;
  }
  for (const auto& t : r.tables) {
    std::vector<cv::Point> poly;
    for (const auto& v : t.polygon_floor) poly.push_back(pixel(v.x(), v.y()));
    cv::polylines(image, poly, true, cv::Scalar(0, 120, 0), 2);
    for (const auto& o : t.objects)
      cv::rectangle(image, pixel(o.max_floor.x(), o.max_floor.y()),
                    pixel(o.min_floor.x(), o.min_floor.y()), cv::Scalar(0, 0, 200), 2);
  }
  cv::circle(image, pixel(0.0, 0.0), 6, cv::Scalar(0, 0, 0), -1);  // the camera's foot
  int y = 20;
  for (const auto& t : r.tables) {
    cv::putText(image, table_caption(t), cv::Point(8, y), cv::FONT_HERSHEY_SIMPLEX, 0.55,
                cv::Scalar(0, 0, 0), 1);
    y += 22;
  }
  if (r.tables.empty())
    cv::putText(image, "no table", cv::Point(8, y), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(0, 0, 0), 1);
  return encode(image);
}

}  // namespace coseek::perception
