#include "coseek/datasets/pcd_sequence.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include "coseek/core/atomic_file.hpp"
#include "coseek/core/error.hpp"
#include "coseek/datasets/tum.hpp"
#include "io_util.hpp"

namespace coseek::datasets {
namespace fs = std::filesystem;

std::vector<Eigen::Vector3f> PcdCloud::valid_points() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(valid_count());
  for (const auto& p : points) {
    if (p.allFinite()) out.push_back(p);
  }
  return out;
}

namespace {

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  int offset = 0;  // bytes within a point (binary layout)
};

struct PcdHeader {
  std::vector<PcdField> fields;
  int width = 0;
  int height = 1;
  std::size_t points = 0;
  Eigen::Isometry3d viewpoint = Eigen::Isometry3d::Identity();
  std::string data;             // ascii, binary, binary_compressed
  std::size_t data_offset = 0;  // byte offset of the body
  int data_line = 0;
  std::size_t point_size = 0;
};

// Parses and validates the header; errors "FILE:LINE: problem".
PcdHeader parse_header(const fs::path& path, std::istream& in) {
  const std::string file = path.string();
  PcdHeader h;
  std::string line;
  int number = 0;
  std::size_t offset = 0;
  bool have_fields = false, have_size = false, have_type = false, have_count = false;
  bool have_width = false, have_points = false;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  int fields_line = 0;
  while (std::getline(in, line)) {
    ++number;
    offset += line.size() + 1;
    const auto tok = detail::split_ws(line);
    if (tok.empty() || tok[0][0] == '#') continue;
    const std::string& key = tok[0];
    auto ints = [&](std::size_t expected) {
      std::vector<int> out;
      if (tok.size() - 1 != expected) {
        throw Error::at_line(file, number,
                             key + " has " + std::to_string(tok.size() - 1) +
                                 " entries, FIELDS has " + std::to_string(expected));
      }
      for (std::size_t i = 1; i < tok.size(); ++i) {
        const auto v = detail::parse_int(tok[i]);
        if (!v || *v <= 0 || *v > 1 << 20) {
          throw Error::at_line(file, number, key + ": bad value '" + tok[i] + "'");
        }
        out.push_back(static_cast<int>(*v));
      }
      return out;
    };
    auto one_int = [&]() -> long long {
      const auto v = tok.size() == 2 ? detail::parse_int(tok[1]) : std::nullopt;
      if (!v || *v < 0) throw Error::at_line(file, number, key + ": expected one integer >= 0");
      return *v;
    };
    if (key == "VERSION") {
      continue;
    } else if (key == "FIELDS") {
      if (tok.size() < 2) throw Error::at_line(file, number, "FIELDS lists no field");
      for (std::size_t i = 1; i < tok.size(); ++i) h.fields.push_back({tok[i]});
      have_fields = true;
      fields_line = number;
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (!have_fields) throw Error::at_line(file, number, key + " before FIELDS");
      if (key == "SIZE") {
        sizes = ints(h.fields.size());
        have_size = true;
      } else if (key == "COUNT") {
        counts = ints(h.fields.size());
        have_count = true;
      } else {
        if (tok.size() - 1 != h.fields.size()) {
          throw Error::at_line(file, number,
                               "TYPE has " + std::to_string(tok.size() - 1) +
                                   " entries, FIELDS has " + std::to_string(h.fields.size()));
        }
        for (std::size_t i = 1; i < tok.size(); ++i) {
          if (tok[i] != "F" && tok[i] != "I" && tok[i] != "U") {
            throw Error::at_line(file, number, "TYPE must be F, I or U, got '" + tok[i] + "'");
          }
          types.push_back(tok[i][0]);
        }
        have_type = true;
      }
    } else if (key == "WIDTH") {
      h.width = static_cast<int>(one_int());
      have_width = true;
    } else if (key == "HEIGHT") {
      h.height = static_cast<int>(one_int());
    } else if (key == "POINTS") {
      h.points = static_cast<std::size_t>(one_int());
      have_points = true;
    } else if (key == "VIEWPOINT") {
      if (tok.size() != 8) {
        throw Error::at_line(file, number, "VIEWPOINT needs 7 numbers: tx ty tz qw qx qy qz");
      }
      double v[7];
      for (int i = 0; i < 7; ++i)
        v[i] = detail::finite_or_throw(tok[i + 1], file, number, "VIEWPOINT");
      Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
      if (!(q.norm() > 1e-6)) throw Error::at_line(file, number, "VIEWPOINT quaternion is zero");
      h.viewpoint.linear() = q.normalized().toRotationMatrix();
      h.viewpoint.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    } else if (key == "DATA") {
      if (tok.size() != 2 ||
          (tok[1] != "ascii" && tok[1] != "binary" && tok[1] != "binary_compressed")) {
        throw Error::at_line(file, number, "DATA must be ascii, binary or binary_compressed");
      }
      h.data = tok[1];
      h.data_offset = offset;
      h.data_line = number;
      break;
    } else {
      throw Error::at_line(file, number, "unknown header entry '" + detail::excerpt(key) + "'");
    }
  }
  if (number == 0) throw Error::in_file(file, "empty file");
  if (h.data.empty()) throw Error::in_file(file, "truncated or bad header: no DATA line");
  if (!have_fields || !have_size || !have_type) {
    throw Error::at_line(file, h.data_line, "header lacks FIELDS, SIZE or TYPE before DATA");
  }
  if (!have_width) throw Error::at_line(file, h.data_line, "header lacks WIDTH");
  if (!have_count) counts.assign(h.fields.size(), 1);
  const std::size_t wh = static_cast<std::size_t>(h.width) * static_cast<std::size_t>(h.height);
  if (!have_points) h.points = wh;
  if (h.points != wh) {
    throw Error::at_line(
        file, h.data_line,
        "POINTS " + std::to_string(h.points) + " != WIDTH x HEIGHT " + std::to_string(wh));
  }
  int off = 0;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    PcdField& f = h.fields[i];
    f.size = sizes[i];
    f.type = types[i];
    f.count = counts[i];
    f.offset = off;
    off += f.size * f.count;
  }
  h.point_size = static_cast<std::size_t>(off);
  for (const char* axis : {"x", "y", "z"}) {
    auto it = std::find_if(h.fields.begin(), h.fields.end(),
                           [&](const PcdField& f) { return f.name == axis; });
    if (it == h.fields.end()) {
      throw Error::at_line(file, fields_line, std::string("no field '") + axis + "'");
    }
    if (it->type != 'F' || it->size != 4 || it->count != 1) {
      throw Error::at_line(file, fields_line,
                           std::string("field '") + axis + "' must be one 4-byte float");
    }
  }
  return h;
}

std::uint32_t read_u32(std::istream& in) {
  unsigned char b[4] = {0, 0, 0, 0};
  in.read(reinterpret_cast<char*>(b), 4);
  return static_cast<std::uint32_t>(b[0]) | (static_cast<std::uint32_t>(b[1]) << 8) |
         (static_cast<std::uint32_t>(b[2]) << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
}

// Checks that the body holds all points (PCL would otherwise fail with a console message only).
// Every value of an ASCII point line is a number of its field's type (PCL's reader would take
// "banana" as 0): F a decimal or nan/inf, I an integer, U a non-negative integer. Errors name the
// value's line and column.
void check_ascii_values(const std::string& file, int number, const std::string& line,
                        const std::vector<PcdField>& fields) {
  std::size_t pos = 0;
  for (const PcdField& f : fields) {
    for (int k = 0; k < f.count; ++k) {
      while (pos < line.size() && std::isspace(static_cast<unsigned char>(line[pos]))) ++pos;
      std::size_t end = pos;
      while (end < line.size() && !std::isspace(static_cast<unsigned char>(line[end]))) ++end;
      const std::string value = line.substr(pos, end - pos);
      char* stop = nullptr;
      errno = 0;
      bool ok = false;
      if (f.type == 'F') {
        (void)std::strtod(value.c_str(), &stop);
        ok = stop == value.c_str() + value.size();
      } else {
        (void)std::strtoll(value.c_str(), &stop, 10);
        ok = stop == value.c_str() + value.size() && errno == 0 &&
             (f.type == 'I' || value.find('-') == std::string::npos);
      }
      if (!ok || value.empty()) {
        const char* kind = f.type == 'F'   ? "a number"
                           : f.type == 'I' ? "an integer"
                                           : "a non-negative integer";
        throw Error::at(file, number, static_cast<int>(pos) + 1,
                        "field " + f.name + " must be " + kind + ", got '" + value + "'");
      }
      pos = end;
    }
  }
}

void check_body(const fs::path& path, const PcdHeader& h) {
  const std::string file = path.string();
  const std::uintmax_t file_size = fs::file_size(path);
  const std::size_t available = file_size > h.data_offset ? file_size - h.data_offset : 0;
  if (h.data == "binary") {
    const std::size_t need = h.points * h.point_size;
    if (available < need) {
      throw Error::in_file(file, "truncated: " + std::to_string(h.points) + " points need " +
                                     std::to_string(need) + " bytes after the header, found " +
                                     std::to_string(available));
    }
  } else if (h.data == "binary_compressed") {
    if (h.points == 0) return;
    std::ifstream in(path, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(h.data_offset));
    const std::uint32_t compressed = read_u32(in);
    const std::uint32_t uncompressed = read_u32(in);
    if (!in || available < 8 || available - 8 < compressed) {
      throw Error::in_file(file, "truncated: compressed body needs " +
                                     std::to_string(static_cast<std::size_t>(compressed) + 8) +
                                     " bytes after the header, found " + std::to_string(available));
    }
    if (uncompressed != h.points * h.point_size) {
      throw Error::in_file(file, "corrupt compressed body: uncompressed size " +
                                     std::to_string(uncompressed) + " does not match " +
                                     std::to_string(h.points) + " points");
    }
  } else {
    std::ifstream in(path, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(h.data_offset));
    std::string line;
    std::size_t rows = 0;
    int number = h.data_line;
    std::size_t expected = 0;
    for (const auto& f : h.fields) expected += static_cast<std::size_t>(f.count);
    while (std::getline(in, line)) {
      ++number;
      const auto tok = detail::split_ws(line);
      if (tok.empty()) continue;
      if (tok.size() != expected) {
        throw Error::at_line(
            file, number,
            "expected " + std::to_string(expected) + " values, got " + std::to_string(tok.size()));
      }
      check_ascii_values(file, number, line, h.fields);
      ++rows;
    }
    if (rows < h.points) {
      throw Error::in_file(file, "truncated: " + std::to_string(rows) + " of " +
                                     std::to_string(h.points) + " points present");
    }
  }
}

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string viewpoint_line(const Eigen::Isometry3d& pose) {
  Eigen::Quaterniond q(pose.rotation());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  const Eigen::Vector3d t = pose.translation();
  return "VIEWPOINT " + exact(t.x()) + " " + exact(t.y()) + " " + exact(t.z()) + " " +
         exact(q.w()) + " " + exact(q.x()) + " " + exact(q.y()) + " " + exact(q.z());
}

std::uint32_t pack_rgb(const std::array<std::uint8_t, 3>& c) {
  return (static_cast<std::uint32_t>(c[0]) << 16) | (static_cast<std::uint32_t>(c[1]) << 8) |
         static_cast<std::uint32_t>(c[2]);
}

}  // namespace

PcdCloud read_pcd(const fs::path& path) {
  const std::string file = path.string();
  PcdHeader h;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error::in_file(file, fs::exists(path) ? "cannot open" : "file not found");
    h = parse_header(path, in);
  }
  check_body(path, h);

  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  pcl::PCDReader reader;
  if (reader.read(file, blob, origin, orientation, version) != 0) {
    throw Error::in_file(file, "cannot read the point data (corrupt body)");
  }
  if (blob.width * blob.height != h.points) {
    throw Error::in_file(file, "point count read differs from the header");
  }
  auto find = [&](const char* name) -> const pcl::PCLPointField* {
    for (const auto& f : blob.fields) {
      if (f.name == name) return &f;
    }
    return nullptr;
  };
  const pcl::PCLPointField* fx = find("x");
  const pcl::PCLPointField* fy = find("y");
  const pcl::PCLPointField* fz = find("z");
  const pcl::PCLPointField* frgb = find("rgb");
  if (!frgb) frgb = find("rgba");
  if (frgb && pcl::getFieldSize(frgb->datatype) != 4) frgb = nullptr;
  if (!fx || !fy || !fz) throw Error::in_file(file, "no x/y/z fields");

  PcdCloud cloud;
  cloud.width = static_cast<int>(blob.width);
  cloud.height = static_cast<int>(blob.height);
  cloud.world_T_sensor = h.viewpoint;
  const std::size_t n = h.points;
  cloud.points.resize(n);
  if (frgb) cloud.rgb.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = blob.data.data() + i * blob.point_step;
    float x, y, z;
    std::memcpy(&x, p + fx->offset, 4);
    std::memcpy(&y, p + fy->offset, 4);
    std::memcpy(&z, p + fz->offset, 4);
    cloud.points[i] = Eigen::Vector3f(x, y, z);
    if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) ++cloud.nan_count;
    if (frgb) {
      std::uint32_t packed;
      std::memcpy(&packed, p + frgb->offset, 4);
      cloud.rgb[i] = {static_cast<std::uint8_t>((packed >> 16) & 0xff),
                      static_cast<std::uint8_t>((packed >> 8) & 0xff),
                      static_cast<std::uint8_t>(packed & 0xff)};
    }
  }
  return cloud;
}

void write_pcd(const fs::path& path, const PcdCloud& cloud, PcdFormat format) {
  const std::size_t n = cloud.points.size();
  if (static_cast<std::size_t>(cloud.width) * static_cast<std::size_t>(cloud.height) != n) {
    throw std::invalid_argument("write_pcd: width x height != number of points");
  }
  if (cloud.has_rgb() && cloud.rgb.size() != n) {
    throw std::invalid_argument("write_pcd: rgb size != number of points");
  }
  const bool rgb = cloud.has_rgb();
  std::string header = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n";
  header += rgb ? "FIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                : "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  header += "WIDTH " + std::to_string(cloud.width) + "\nHEIGHT " + std::to_string(cloud.height) +
            "\n" + viewpoint_line(cloud.world_T_sensor) + "\nPOINTS " + std::to_string(n) + "\n";
  const std::size_t step = rgb ? 16 : 12;
  std::string body;
  if (format == PcdFormat::kAscii) {
    header += "DATA ascii\n";
    char buf[96];
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = cloud.points[i];
      auto num = [](float v) -> std::string {
        if (std::isnan(v)) return "nan";
        char b[32];
        std::snprintf(b, sizeof(b), "%.9g", static_cast<double>(v));
        return b;
      };
      body += num(p.x()) + " " + num(p.y()) + " " + num(p.z());
      if (rgb) {
        std::snprintf(buf, sizeof(buf), " %u", pack_rgb(cloud.rgb[i]));
        body += buf;
      }
      body += '\n';
    }
    write_bytes_atomically(path, header + body);
    return;
  }
  body.resize(n * step);
  for (std::size_t i = 0; i < n; ++i) {
    char* p = body.data() + i * step;
    std::memcpy(p, cloud.points[i].data(), 12);
    if (rgb) {
      const std::uint32_t packed = pack_rgb(cloud.rgb[i]);
      std::memcpy(p + 12, &packed, 4);
    }
  }
  if (format == PcdFormat::kBinary) {
    header += "DATA binary\n";
    write_bytes_atomically(path, header + body);
    return;
  }
  // binary_compressed: PCL's LZF writer, then our header (exact VIEWPOINT) in front of its body.
  pcl::PCLPointCloud2 blob;
  blob.width = static_cast<std::uint32_t>(cloud.width);
  blob.height = static_cast<std::uint32_t>(cloud.height);
  blob.point_step = static_cast<std::uint32_t>(step);
  blob.row_step = blob.point_step * blob.width;
  blob.is_dense = cloud.nan_count == 0;
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (int f = 0; f < (rgb ? 4 : 3); ++f) {
    pcl::PCLPointField field;
    field.name = names[f];
    field.offset = static_cast<std::uint32_t>(4 * f);
    field.datatype = f < 3 ? pcl::PCLPointField::FLOAT32 : pcl::PCLPointField::UINT32;
    field.count = 1;
    blob.fields.push_back(field);
  }
  blob.data.assign(body.begin(), body.end());
  std::ostringstream os;
  pcl::PCDWriter writer;
  if (writer.writeBinaryCompressed(os, blob) != 0) {
    throw std::runtime_error("write_pcd: PCL could not compress " + path.string());
  }
  const std::string written = os.str();
  const std::string marker = "DATA binary_compressed\n";
  const std::size_t at = written.find(marker);
  if (at == std::string::npos) throw std::runtime_error("write_pcd: unexpected PCL output");
  write_bytes_atomically(path, header + marker + written.substr(at + marker.size()));
}

// ---------------------------------------------------------------------------------------------

PcdSequenceWriter::PcdSequenceWriter(fs::path dir, PcdFormat format)
    : dir_(std::move(dir)), format_(format) {
  std::error_code ec;
  fs::create_directories(dir_ / "clouds", ec);
  if (ec) throw Error::in_file(dir_.string(), "cannot create directory: " + ec.message());
}

void PcdSequenceWriter::add(double timestamp_s, const PcdCloud& cloud) {
  const std::string stamp = format_timestamp(timestamp_s);
  if (!entries_.empty() && !(timestamp_s > entries_.back().timestamp_s &&
                             stamp != format_timestamp(entries_.back().timestamp_s))) {
    throw std::invalid_argument("PcdSequenceWriter: timestamps must increase by at least 1 us");
  }
  const std::string rel = "clouds/" + stamp + ".pcd";
  write_pcd(dir_ / rel, cloud, format_);
  entries_.push_back({timestamp_s, rel, 0});
}

void PcdSequenceWriter::finish() {
  std::string text =
      "# point cloud sequence (coseek): PCD files, VIEWPOINT = sensor pose in the world\n"
      "# timestamp filename\n";
  for (const auto& e : entries_) text += format_timestamp(e.timestamp_s) + " " + e.file + "\n";
  write_bytes_atomically(dir_ / "index.txt", text);
}

PcdSequence PcdSequence::open(const fs::path& dir) {
  if (!fs::is_directory(dir)) {
    throw Error::in_file(dir.string(), fs::exists(dir) ? "not a directory" : "no such directory");
  }
  PcdSequence seq;
  seq.dir_ = dir;
  const fs::path index = dir / "index.txt";
  if (fs::exists(index)) {
    seq.has_index_ = true;
    for (const StampedFile& f : read_index_file(index)) {
      seq.entries_.push_back({f.timestamp_s, f.file, f.line});
    }
    return seq;
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".pcd")
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (std::size_t i = 0; i < files.size(); ++i) {
    const auto t = detail::parse_double(files[i].stem().string());
    seq.entries_.push_back(
        {t && std::isfinite(*t) ? *t : static_cast<double>(i), files[i].filename().string(), 0});
  }
  return seq;
}

PcdCloud PcdSequence::load(std::size_t i) const {
  if (i >= entries_.size()) throw std::out_of_range("PcdSequence::load: index out of range");
  const PcdSequenceEntry& e = entries_[i];
  try {
    return read_pcd(dir_ / e.file);
  } catch (const Error& err) {
    if (!has_index_) throw;
    // "index.txt:LINE: " + the cloud's own error (which names the file).
    throw Error::at_line((dir_ / "index.txt").string(), e.line, err.what());
  }
}

}  // namespace coseek::datasets
