#include "coseek/datasets/tum.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <tuple>

#include <yaml-cpp/yaml.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "io_util.hpp"

namespace coseek::datasets {
namespace fs = std::filesystem;

namespace {

std::string printf_string(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

// Exact round trip of a double in text.
std::string exact(double v) { return printf_string("%.17g", v); }

const std::vector<int>& png_params() {
  // Fixed parameters so the bytes do not depend on library defaults.
  static const std::vector<int> params{cv::IMWRITE_PNG_COMPRESSION, 3};
  return params;
}

std::string encode_png(const cv::Mat& image, const std::string& what) {
  std::vector<std::uint8_t> buf;
  if (!cv::imencode(".png", image, buf, png_params())) {
    throw std::runtime_error("PNG encoding failed for " + what);
  }
  return std::string(buf.begin(), buf.end());
}

cv::Mat decode_png(const std::string& bytes, const std::string& source, int expected_depth) {
  static const char kSignature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  if (bytes.empty()) throw Error(source + ": empty file");
  if (bytes.size() < 8 || !std::equal(kSignature, kSignature + 8, bytes.begin())) {
    throw Error(source + ": not a PNG image");
  }
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat image;
  try {
    image = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    image = cv::Mat();
  }
  if (image.empty()) throw Error(source + ": cannot decode PNG (corrupt or truncated)");
  if (image.depth() != expected_depth) {
    throw Error(source + ": expected a " +
                std::string(expected_depth == CV_16U ? "16-bit" : "8-bit") + " PNG");
  }
  return image;
}

std::string header(const std::string& kind, const std::string& description,
                   const std::string& columns) {
  std::string h = "# " + kind + "\n";
  if (!description.empty()) h += "# coseek: " + description + "\n";
  h += "# " + columns + "\n";
  return h;
}

constexpr const char* kScansHeader =
    "# laser scans (coseek)\n"
    "# timestamp x y yaw height angle_min angle_increment range_min range_max count ranges...\n"
    "# seconds; laser pose in the world plane: metres, yaw radians; height of the scan plane "
    "(m);\n"
    "# beam i has bearing angle_min + i * angle_increment (radians, sensor frame); ranges in "
    "metres;\n"
    "# inf = no return within range_max, nan = invalid reading\n";

std::string format_range(float r) {
  if (std::isnan(r)) return "nan";
  if (!std::isfinite(r)) return "inf";
  return printf_string("%.4f", static_cast<double>(r));
}

}  // namespace

perception::CameraIntrinsics tum_default_intrinsics() {
  perception::CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 525.0;
  k.fy = 525.0;
  k.cx = 319.5;
  k.cy = 239.5;
  k.min_depth_m = 0.0;
  k.max_depth_m = 65535.0 / kTumDepthScale;
  return k;
}

std::string format_timestamp(double timestamp_s) { return printf_string("%.6f", timestamp_s); }

// ---------------------------------------------------------------------------------------------
// Encoding and decoding

EncodedFrame encode_frame(const perception::RgbdFrame& frame, bool with_labels) {
  const int w = frame.intrinsics.width, h = frame.intrinsics.height;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (w <= 0 || h <= 0) throw std::invalid_argument("encode_frame: empty image size");
  if (frame.rgb.size() != 3 * n || frame.depth_m.size() != n) {
    throw std::invalid_argument("encode_frame: image buffers do not match the intrinsics size");
  }
  EncodedFrame out;
  out.timestamp_s = frame.timestamp_s;
  out.world_T_camera = frame.world_T_camera;
  {
    cv::Mat bgr(h, w, CV_8UC3);
    for (std::size_t i = 0; i < n; ++i) {
      bgr.data[3 * i + 0] = frame.rgb[3 * i + 2];
      bgr.data[3 * i + 1] = frame.rgb[3 * i + 1];
      bgr.data[3 * i + 2] = frame.rgb[3 * i + 0];
    }
    out.rgb_png = encode_png(bgr, "rgb");
  }
  {
    cv::Mat depth(h, w, CV_16UC1);
    auto* d = reinterpret_cast<std::uint16_t*>(depth.data);
    for (std::size_t i = 0; i < n; ++i) {
      const double z = frame.depth_m[i];
      if (!std::isfinite(z) || z <= 0.0) {
        d[i] = 0;
      } else {
        d[i] = static_cast<std::uint16_t>(std::min(65535.0, std::round(z * kTumDepthScale)));
      }
    }
    out.depth_png = encode_png(depth, "depth");
  }
  if (with_labels) {
    if (frame.labels.size() != n) {
      throw std::invalid_argument("encode_frame: labels requested but the frame has none");
    }
    cv::Mat labels(h, w, CV_16UC1);
    std::copy(frame.labels.begin(), frame.labels.end(),
              reinterpret_cast<std::uint16_t*>(labels.data));
    out.labels_png = encode_png(labels, "labels");
  }
  return out;
}

std::vector<std::uint8_t> decode_rgb_png(const std::string& bytes, const std::string& source,
                                         int& width, int& height) {
  const cv::Mat image = decode_png(bytes, source, CV_8U);
  width = image.cols;
  height = image.rows;
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  std::vector<std::uint8_t> rgb(3 * n);
  const int ch = image.channels();
  for (int v = 0; v < height; ++v) {
    const std::uint8_t* row = image.ptr<std::uint8_t>(v);
    for (int u = 0; u < width; ++u) {
      const std::size_t o = 3 * (static_cast<std::size_t>(v) * width + u);
      if (ch == 1) {
        rgb[o] = rgb[o + 1] = rgb[o + 2] = row[u];
      } else {  // BGR or BGRA
        rgb[o + 0] = row[ch * u + 2];
        rgb[o + 1] = row[ch * u + 1];
        rgb[o + 2] = row[ch * u + 0];
      }
    }
  }
  return rgb;
}

std::vector<float> decode_depth_png(const std::string& bytes, const std::string& source,
                                    double depth_scale, int& width, int& height) {
  const cv::Mat image = decode_png(bytes, source, CV_16U);
  if (image.channels() != 1) throw Error(source + ": a depth image must have one channel");
  width = image.cols;
  height = image.rows;
  std::vector<float> depth(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  for (int v = 0; v < height; ++v) {
    const std::uint16_t* row = image.ptr<std::uint16_t>(v);
    for (int u = 0; u < width; ++u) {
      depth[static_cast<std::size_t>(v) * width + u] =
          static_cast<float>(static_cast<double>(row[u]) / depth_scale);
    }
  }
  return depth;
}

std::vector<std::uint16_t> decode_labels_png(const std::string& bytes, const std::string& source,
                                             int& width, int& height) {
  const cv::Mat image = decode_png(bytes, source, CV_16U);
  if (image.channels() != 1) throw Error(source + ": a label image must have one channel");
  width = image.cols;
  height = image.rows;
  std::vector<std::uint16_t> labels(static_cast<std::size_t>(width) * height);
  for (int v = 0; v < height; ++v) {
    const std::uint16_t* row = image.ptr<std::uint16_t>(v);
    std::copy(row, row + width, labels.begin() + static_cast<std::ptrdiff_t>(v) * width);
  }
  return labels;
}

// ---------------------------------------------------------------------------------------------
// Writing

std::string format_pose_line(double timestamp_s, const Eigen::Isometry3d& pose) {
  Eigen::Quaterniond q(pose.rotation());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;  // one canonical sign: identical bytes for the same pose
  const Eigen::Vector3d t = pose.translation();
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f", timestamp_s, t.x(),
                t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  return buf;
}

std::string format_scan_line(const mapping::LaserScan& scan) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%.6f %.9f %.9f %.9f %.6f %.9f %.9f %.6f %.6f %zu",
                scan.timestamp_s, scan.world_T_laser.x, scan.world_T_laser.y,
                scan.world_T_laser.yaw, scan.height_m, scan.angle_min_rad, scan.angle_increment_rad,
                scan.range_min_m, scan.range_max_m, scan.ranges_m.size());
  std::string line = buf;
  line.reserve(line.size() + 8 * scan.ranges_m.size());
  for (float r : scan.ranges_m) {
    line += ' ';
    line += format_range(r);
  }
  return line;
}

std::string intrinsics_yaml(const perception::CameraIntrinsics& k) {
  std::string s;
  s += "# coseek camera intrinsics: pinhole model in pixels, pixel (u, v) sees the ray\n";
  s += "# ((u - cx) / fx, (v - cy) / fy, 1) in the optical frame (z forward, x right, y down).\n";
  s += "# Depth PNG value / depth_scale = depth in metres along z; 0 = no reading.\n";
  s += "width: " + std::to_string(k.width) + "\n";
  s += "height: " + std::to_string(k.height) + "\n";
  s += "fx: " + exact(k.fx) + "\n";
  s += "fy: " + exact(k.fy) + "\n";
  s += "cx: " + exact(k.cx) + "\n";
  s += "cy: " + exact(k.cy) + "\n";
  s += "depth_scale: " + exact(kTumDepthScale) + "\n";
  s += "min_depth_m: " + exact(k.min_depth_m) + "\n";
  s += "max_depth_m: " + exact(k.max_depth_m) + "\n";
  return s;
}

TumWriter::TumWriter(fs::path dir, perception::CameraIntrinsics intrinsics,
                     TumWriterOptions options)
    : dir_(std::move(dir)), intrinsics_(intrinsics), options_(std::move(options)) {
  std::error_code ec;
  fs::create_directories(dir_ / "rgb", ec);
  if (!ec) fs::create_directories(dir_ / "depth", ec);
  if (!ec && options_.write_labels) fs::create_directories(dir_ / "labels", ec);
  if (ec) throw Error::in_file(dir_.string(), "cannot create directory: " + ec.message());
}

TumWriter::~TumWriter() {
  if (scans_ && !finished_) {
    scans_.reset();
    std::error_code ec;
    fs::remove(dir_ / "scans.txt.partial", ec);
  }
}

void TumWriter::add_frame(const perception::RgbdFrame& frame) {
  add_encoded(encode_frame(frame, options_.write_labels));
}

void TumWriter::add_encoded(const EncodedFrame& frame) {
  if (finished_) throw std::logic_error("TumWriter: add after finish()");
  const std::string stamp = format_timestamp(frame.timestamp_s);
  if (!frames_.empty() &&
      !(frame.timestamp_s > std::stod(frames_.back().stamp) && stamp != frames_.back().stamp)) {
    throw std::invalid_argument("TumWriter: frame timestamps must increase by at least 1 us (" +
                                stamp + " after " + frames_.back().stamp + ")");
  }
  write_bytes_atomically(dir_ / "rgb" / (stamp + ".png"), frame.rgb_png);
  write_bytes_atomically(dir_ / "depth" / (stamp + ".png"), frame.depth_png);
  if (options_.write_labels) {
    if (frame.labels_png.empty()) {
      throw std::invalid_argument("TumWriter: labels requested but frame " + stamp + " has none");
    }
    write_bytes_atomically(dir_ / "labels" / (stamp + ".png"), frame.labels_png);
  }
  frames_.push_back({stamp, frame.world_T_camera});
}

void TumWriter::add_scan(const mapping::LaserScan& scan) {
  if (finished_) throw std::logic_error("TumWriter: add after finish()");
  if (!scans_) {
    scans_ = std::make_unique<std::ofstream>(dir_ / "scans.txt.partial", std::ios::trunc);
    if (!*scans_) throw Error::in_file((dir_ / "scans.txt").string(), "cannot open for writing");
    *scans_ << kScansHeader;
  }
  *scans_ << format_scan_line(scan) << '\n';
  ++scan_count_;
}

void TumWriter::finish() {
  if (finished_) return;
  auto write_index = [&](const std::string& name, const std::string& kind,
                         const std::string& folder) {
    std::string text = header(kind, options_.description, "timestamp filename");
    for (const FrameRecord& f : frames_) text += f.stamp + " " + folder + "/" + f.stamp + ".png\n";
    write_bytes_atomically(dir_ / name, text);
  };
  write_index("rgb.txt", "color images", "rgb");
  write_index("depth.txt", "depth maps", "depth");
  if (options_.write_labels) write_index("labels.txt", "ground-truth labels", "labels");
  {
    std::string text = header("ground truth trajectory (camera optical frame in the world)",
                              options_.description, "timestamp tx ty tz qx qy qz qw");
    for (const FrameRecord& f : frames_) {
      text += format_pose_line(std::stod(f.stamp), f.world_T_camera) + "\n";
    }
    write_bytes_atomically(dir_ / "groundtruth.txt", text);
  }
  write_bytes_atomically(dir_ / "intrinsics.yaml", intrinsics_yaml(intrinsics_));
  if (!scans_) {
    write_bytes_atomically(dir_ / "scans.txt", kScansHeader);
  } else {
    scans_->flush();
    const bool ok = static_cast<bool>(*scans_);
    scans_.reset();
    if (!ok) throw Error::in_file((dir_ / "scans.txt").string(), "write failed");
    fs::rename(dir_ / "scans.txt.partial", dir_ / "scans.txt");
  }
  finished_ = true;
}

// ---------------------------------------------------------------------------------------------
// Reading index files

namespace {

// Calls on_line(line_number, tokens) for each non-comment, non-blank line.
template <typename F>
void for_each_data_line(const fs::path& path, F&& on_line) {
  std::ifstream in(path);
  if (!in) {
    throw Error::in_file(path.string(), fs::exists(path) ? "cannot open" : "file not found");
  }
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto tokens = detail::split_ws(line);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    on_line(number, line, tokens);
  }
  if (in.bad()) throw Error::in_file(path.string(), "read error");
}

}  // namespace

std::vector<StampedFile> read_index_file(const fs::path& path) {
  std::vector<StampedFile> out;
  const std::string file = path.string();
  for_each_data_line(
      path, [&](int line, const std::string& text, const std::vector<std::string>& tokens) {
        if (tokens.size() != 2) {
          throw Error::at_line(
              file, line, "expected 'timestamp filename', got '" + detail::excerpt(text) + "'");
        }
        StampedFile f;
        f.timestamp_s = detail::finite_or_throw(tokens[0], file, line, "timestamp");
        f.file = tokens[1];
        f.line = line;
        out.push_back(std::move(f));
      });
  return out;
}

std::vector<StampedPose> read_groundtruth(const fs::path& path) {
  std::vector<StampedPose> out;
  const std::string file = path.string();
  for_each_data_line(path, [&](int line, const std::string& text,
                               const std::vector<std::string>& tokens) {
    if (tokens.size() != 8) {
      throw Error::at_line(file, line,
                           "expected 'timestamp tx ty tz qx qy qz qw' (8 numbers), got " +
                               std::to_string(tokens.size()) + " fields: '" +
                               detail::excerpt(text) + "'");
    }
    static const char* kNames[8] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = detail::finite_or_throw(tokens[i], file, line, kNames[i]);
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (!(norm > 1e-6)) throw Error::at_line(file, line, "quaternion has zero length");
    if (std::abs(norm - 1.0) > 1e-2) {
      throw Error::at_line(file, line, "quaternion is not normalised (length " + exact(norm) + ")");
    }
    q.normalize();
    StampedPose p;
    p.timestamp_s = v[0];
    p.pose = Eigen::Isometry3d::Identity();
    p.pose.linear() = q.toRotationMatrix();
    p.pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    p.line = line;
    out.push_back(p);
  });
  std::stable_sort(out.begin(), out.end(), [](const StampedPose& a, const StampedPose& b) {
    return a.timestamp_s < b.timestamp_s;
  });
  return out;
}

perception::CameraIntrinsics read_intrinsics_yaml(const fs::path& path, double* depth_scale) {
  const std::string file = path.string();
  const auto bytes = detail::read_bytes(path);
  if (!bytes) throw Error::in_file(file, fs::exists(path) ? "cannot open" : "file not found");
  YAML::Node root;
  try {
    root = YAML::Load(*bytes);
  } catch (const YAML::ParserException& e) {
    throw Error::at(file, e.mark.line + 1, e.mark.column + 1, e.msg);
  }
  if (!root.IsMap()) throw Error::in_file(file, "expected a mapping of intrinsics");
  perception::CameraIntrinsics k;
  k.min_depth_m = 0.0;
  k.max_depth_m = 65535.0 / kTumDepthScale;
  double scale = kTumDepthScale;
  std::set<std::string> seen;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Mark mark = kv.second.Mark();
    auto num = [&]() {
      try {
        const double v = kv.second.as<double>();
        if (!std::isfinite(v)) throw YAML::Exception(mark, "");
        return v;
      } catch (const YAML::Exception&) {
        throw Error::at(file, mark.line + 1, mark.column + 1, key + ": expected a number");
      }
    };
    auto positive = [&]() {
      const double v = num();
      if (!(v > 0)) throw Error::at(file, mark.line + 1, mark.column + 1, key + ": must be > 0");
      return v;
    };
    auto integer = [&]() {
      const double v = positive();
      if (v != std::floor(v) || v > 100000) {
        throw Error::at(file, mark.line + 1, mark.column + 1, key + ": expected a pixel count");
      }
      return static_cast<int>(v);
    };
    if (key == "width") {
      k.width = integer();
    } else if (key == "height") {
      k.height = integer();
    } else if (key == "fx") {
      k.fx = positive();
    } else if (key == "fy") {
      k.fy = positive();
    } else if (key == "cx") {
      k.cx = num();
    } else if (key == "cy") {
      k.cy = num();
    } else if (key == "depth_scale") {
      scale = positive();
    } else if (key == "min_depth_m") {
      k.min_depth_m = num();
    } else if (key == "max_depth_m") {
      k.max_depth_m = positive();
    } else {
      const YAML::Mark km = kv.first.Mark();
      throw Error::at(file, km.line + 1, km.column + 1,
                      "unknown key '" + key +
                          "' (expected width, height, fx, fy, cx, cy, depth_scale, min_depth_m, "
                          "max_depth_m)");
    }
    seen.insert(key);
  }
  for (const char* required : {"width", "height", "fx", "fy", "cx", "cy"}) {
    if (!seen.count(required)) {
      throw Error::in_file(file, std::string("missing key '") + required + "'");
    }
  }
  if (depth_scale) *depth_scale = scale;
  return k;
}

std::vector<std::pair<std::size_t, std::size_t>> associate_timestamps(const std::vector<double>& a,
                                                                      const std::vector<double>& b,
                                                                      double max_dt_s) {
  // Candidates: for each a, the b within the window (b sorted by time, then binary search).
  std::vector<std::size_t> b_order(b.size());
  for (std::size_t j = 0; j < b.size(); ++j) b_order[j] = j;
  std::stable_sort(b_order.begin(), b_order.end(),
                   [&](std::size_t x, std::size_t y) { return b[x] < b[y]; });
  std::vector<double> b_sorted(b.size());
  for (std::size_t j = 0; j < b.size(); ++j) b_sorted[j] = b[b_order[j]];
  struct Candidate {
    double dt;
    std::size_t i, j;
  };
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < a.size(); ++i) {
    auto it = std::lower_bound(b_sorted.begin(), b_sorted.end(), a[i] - max_dt_s);
    for (; it != b_sorted.end() && *it <= a[i] + max_dt_s; ++it) {
      const std::size_t j = b_order[static_cast<std::size_t>(it - b_sorted.begin())];
      const double dt = std::abs(a[i] - b[j]);
      if (dt < max_dt_s) candidates.push_back({dt, i, j});
    }
  }
  // Closest first; ties by a's then b's time, then index (associate.py sorts (dt, a, b)).
  std::sort(candidates.begin(), candidates.end(), [&](const Candidate& x, const Candidate& y) {
    return std::make_tuple(x.dt, a[x.i], b[x.j], x.i, x.j) <
           std::make_tuple(y.dt, a[y.i], b[y.j], y.i, y.j);
  });
  std::vector<char> used_a(a.size(), 0), used_b(b.size(), 0);
  std::vector<std::pair<std::size_t, std::size_t>> matches;
  for (const Candidate& c : candidates) {
    if (used_a[c.i] || used_b[c.j]) continue;
    used_a[c.i] = used_b[c.j] = 1;
    matches.emplace_back(c.i, c.j);
  }
  std::sort(matches.begin(), matches.end(), [&](const auto& x, const auto& y) {
    return std::make_pair(a[x.first], x.first) < std::make_pair(a[y.first], y.first);
  });
  return matches;
}

std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<StampedPose>& samples, double t,
                                                  double max_gap_s) {
  if (samples.empty() || !std::isfinite(t)) return std::nullopt;
  constexpr double kExact = 1e-9;
  if (t < samples.front().timestamp_s - kExact || t > samples.back().timestamp_s + kExact) {
    return std::nullopt;
  }
  auto it = std::lower_bound(samples.begin(), samples.end(), t,
                             [](const StampedPose& p, double v) { return p.timestamp_s < v; });
  if (it != samples.end() && std::abs(it->timestamp_s - t) <= kExact) return it->pose;
  if (it != samples.begin() && std::abs(std::prev(it)->timestamp_s - t) <= kExact) {
    return std::prev(it)->pose;
  }
  if (it == samples.end() || it == samples.begin()) return std::nullopt;
  const StampedPose& p1 = *it;
  const StampedPose& p0 = *std::prev(it);
  const double gap = p1.timestamp_s - p0.timestamp_s;
  if (gap > max_gap_s) return std::nullopt;
  const double alpha = (t - p0.timestamp_s) / gap;
  const Eigen::Quaterniond q0(p0.pose.rotation()), q1(p1.pose.rotation());
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = q0.slerp(alpha, q1).normalized().toRotationMatrix();
  out.translation() = (1.0 - alpha) * p0.pose.translation() + alpha * p1.pose.translation();
  return out;
}

void for_each_scan(const fs::path& path,
                   const std::function<void(const mapping::LaserScan&)>& on_scan) {
  const std::string file = path.string();
  for_each_data_line(path, [&](int line, const std::string&,
                               const std::vector<std::string>& tokens) {
    if (tokens.size() < 10) {
      throw Error::at_line(file, line,
                           "expected 'timestamp x y yaw height angle_min angle_increment "
                           "range_min range_max count ranges...', got " +
                               std::to_string(tokens.size()) + " fields");
    }
    static const char* kNames[9] = {
        "timestamp",       "x",         "y",        "yaw", "height", "angle_min",
        "angle_increment", "range_min", "range_max"};
    double v[9];
    for (int i = 0; i < 9; ++i) v[i] = detail::finite_or_throw(tokens[i], file, line, kNames[i]);
    const auto count = detail::parse_int(tokens[9]);
    if (!count || *count < 0) {
      throw Error::at_line(file, line, "count is not a non-negative integer: '" + tokens[9] + "'");
    }
    if (tokens.size() != 10 + static_cast<std::size_t>(*count)) {
      throw Error::at_line(file, line,
                           "count says " + tokens[9] + " ranges but the line has " +
                               std::to_string(tokens.size() - 10));
    }
    mapping::LaserScan scan;
    scan.timestamp_s = v[0];
    scan.world_T_laser = geometry::Pose2{v[1], v[2], v[3]};
    scan.height_m = v[4];
    scan.angle_min_rad = v[5];
    scan.angle_increment_rad = v[6];
    scan.range_min_m = v[7];
    scan.range_max_m = v[8];
    scan.ranges_m.resize(static_cast<std::size_t>(*count));
    for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
      const std::string& tok = tokens[10 + i];
      const auto r = detail::parse_double(tok);
      if (!r || (std::isfinite(*r) && *r < 0) || (std::isinf(*r) && *r < 0)) {
        throw Error::at_line(
            file, line,
            "range " + std::to_string(i) + " is not a range, inf or nan: '" + tok + "'");
      }
      scan.ranges_m[i] =
          std::isnan(*r) ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(*r);
    }
    on_scan(scan);
  });
}

std::vector<mapping::LaserScan> read_scans(const fs::path& path) {
  std::vector<mapping::LaserScan> out;
  for_each_scan(path, [&](const mapping::LaserScan& s) { out.push_back(s); });
  return out;
}

// ---------------------------------------------------------------------------------------------
// TumSequence

TumSequence TumSequence::open(const fs::path& dir, const TumReadOptions& options) {
  if (!fs::is_directory(dir)) {
    throw Error::in_file(dir.string(), fs::exists(dir) ? "not a directory" : "no such directory");
  }
  TumSequence seq;
  seq.dir_ = dir;
  seq.options_ = options;
  for (const char* required : {"rgb.txt", "depth.txt"}) {
    if (!fs::exists(dir / required)) {
      throw Error::in_file((dir / required).string(),
                           "file not found (a TUM sequence needs rgb.txt and depth.txt)");
    }
  }
  const fs::path intrinsics_path = dir / "intrinsics.yaml";
  seq.has_intrinsics_file_ = fs::exists(intrinsics_path);
  if (seq.has_intrinsics_file_) {
    seq.intrinsics_ = read_intrinsics_yaml(intrinsics_path, &seq.depth_scale_);
  } else {
    seq.intrinsics_ = tum_default_intrinsics();
  }
  if (options.intrinsics) seq.intrinsics_ = *options.intrinsics;

  const auto rgb = read_index_file(dir / "rgb.txt");
  const auto depth = read_index_file(dir / "depth.txt");
  if (fs::exists(dir / "groundtruth.txt"))
    seq.groundtruth_ = read_groundtruth(dir / "groundtruth.txt");
  std::vector<StampedFile> labels;
  if (options.load_labels && fs::exists(dir / "labels.txt")) {
    labels = read_index_file(dir / "labels.txt");
  }

  auto times = [](const std::vector<StampedFile>& files) {
    std::vector<double> t;
    t.reserve(files.size());
    for (const auto& f : files) t.push_back(f.timestamp_s);
    return t;
  };
  const std::vector<double> rgb_t = times(rgb), depth_t = times(depth);
  const auto pairs = associate_timestamps(rgb_t, depth_t, options.max_association_dt_s);
  seq.unmatched_rgb_ = rgb.size() - pairs.size();
  seq.unmatched_depth_ = depth.size() - pairs.size();

  // Labels are rendered with the depth image: same timestamp (within 1 ms).
  std::vector<std::optional<std::size_t>> label_of_depth(depth.size());
  if (!labels.empty()) {
    for (const auto& [d, l] : associate_timestamps(depth_t, times(labels), 0.001)) {
      label_of_depth[d] = l;
    }
  }
  for (const auto& [i, j] : pairs) {
    TumFrameInfo info;
    info.rgb = rgb[i];
    info.depth = depth[j];
    if (label_of_depth[j]) info.labels = labels[*label_of_depth[j]];
    info.world_T_camera =
        interpolate_pose(seq.groundtruth_, depth[j].timestamp_s, options.max_pose_gap_s);
    if (!info.world_T_camera && options.require_pose) {
      ++seq.skipped_without_pose_;
      continue;
    }
    seq.frames_.push_back(std::move(info));
  }
  return seq;
}

bool TumSequence::has_scans() const { return fs::exists(scans_path()); }

perception::RgbdFrame TumSequence::load(std::size_t i) const {
  if (i >= frames_.size()) throw std::out_of_range("TumSequence::load: frame index out of range");
  const TumFrameInfo& info = frames_[i];
  auto load_bytes = [&](const StampedFile& f, const char* index) {
    const fs::path path = dir_ / f.file;
    // "INDEX:LINE: IMAGE": the index line that lists the image, then the image itself.
    const std::string where =
        (dir_ / index).string() + ":" + std::to_string(f.line) + ": " + path.string();
    auto bytes = detail::read_bytes(path);
    if (!bytes) {
      throw Error(where + ": " + (fs::exists(path) ? "cannot read image" : "image file not found"));
    }
    return std::make_pair(std::move(*bytes), where);
  };
  auto check_size = [&](int w, int h, const std::string& where) {
    if (w != intrinsics_.width || h != intrinsics_.height) {
      throw Error(where + ": image is " + std::to_string(w) + "x" + std::to_string(h) +
                  " but the intrinsics say " + std::to_string(intrinsics_.width) + "x" +
                  std::to_string(intrinsics_.height));
    }
  };
  perception::RgbdFrame frame;
  frame.timestamp_s = info.depth.timestamp_s;
  frame.intrinsics = intrinsics_;
  frame.world_T_camera = info.world_T_camera.value_or(Eigen::Isometry3d::Identity());
  int w = 0, h = 0;
  {
    const auto [bytes, where] = load_bytes(info.rgb, "rgb.txt");
    frame.rgb = decode_rgb_png(bytes, where, w, h);
    check_size(w, h, where);
  }
  {
    const auto [bytes, where] = load_bytes(info.depth, "depth.txt");
    frame.depth_m = decode_depth_png(bytes, where, depth_scale_, w, h);
    check_size(w, h, where);
  }
  if (info.labels) {
    const auto [bytes, where] = load_bytes(*info.labels, "labels.txt");
    frame.labels = decode_labels_png(bytes, where, w, h);
    check_size(w, h, where);
  }
  return frame;
}

}  // namespace coseek::datasets
