#pragma once
// Point clouds in PCL's PCD format (v0.7; DATA ascii, binary or binary_compressed), single files
// and sequences. The sensor pose is the file's VIEWPOINT (tx ty tz qw qx qy qz: sensor frame in
// the world). PCL types stay in the .cpp: clouds are plain structs here.
//
// A PCD sequence directory:
//   clouds/<timestamp>.pcd   one cloud per capture, VIEWPOINT = world_T_sensor
//   index.txt                "# comment" header lines, then "timestamp filename"

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace coseek::datasets {

struct PcdCloud {
  // All points in file order (row-major for an organized cloud: index = v * width + u), invalid
  // ones (any non-finite coordinate) included so that the organization is kept.
  std::vector<Eigen::Vector3f> points;
  std::vector<std::array<std::uint8_t, 3>> rgb;  // R, G, B per point; empty without colour
  int width = 0;
  int height = 1;
  Eigen::Isometry3d world_T_sensor = Eigen::Isometry3d::Identity();  // from VIEWPOINT
  std::size_t nan_count = 0;  // points with a non-finite coordinate

  [[nodiscard]] bool organized() const { return height > 1; }
  [[nodiscard]] bool has_rgb() const { return !rgb.empty(); }
  [[nodiscard]] std::size_t valid_count() const { return points.size() - nan_count; }
  // The finite points only (in file order).
  [[nodiscard]] std::vector<Eigen::Vector3f> valid_points() const;
};

enum class PcdFormat { kAscii, kBinary, kBinaryCompressed };

// Reads a PCD file with fields x y z and optionally rgb or rgba (other fields are ignored).
// Throws coseek::Error naming the file (and the header line where it applies) for a missing,
// empty or truncated file, a bad header, or missing x/y/z fields.
[[nodiscard]] PcdCloud read_pcd(const std::filesystem::path& path);
// Writes atomically (temporary file, then rename). Fields x y z (+ rgb when the cloud has it).
void write_pcd(const std::filesystem::path& path, const PcdCloud& cloud,
               PcdFormat format = PcdFormat::kBinary);

struct PcdSequenceEntry {
  double timestamp_s = 0.0;
  std::string file;  // relative to the sequence directory
  int line = 0;      // in index.txt
};

// Writes a PCD sequence into `dir` (created if missing); index.txt is written by finish().
class PcdSequenceWriter {
 public:
  explicit PcdSequenceWriter(std::filesystem::path dir, PcdFormat format = PcdFormat::kBinary);
  // Writes clouds/<timestamp>.pcd with VIEWPOINT = cloud.world_T_sensor.
  void add(double timestamp_s, const PcdCloud& cloud);
  void finish();
  [[nodiscard]] std::size_t size() const { return entries_.size(); }

 private:
  std::filesystem::path dir_;
  PcdFormat format_;
  std::vector<PcdSequenceEntry> entries_;
};

// Reads a PCD sequence lazily: open() reads index.txt only (or, without one, lists *.pcd of the
// directory sorted by name, timestamps from the file names where they parse, else the index).
class PcdSequence {
 public:
  [[nodiscard]] static PcdSequence open(const std::filesystem::path& dir);
  [[nodiscard]] std::size_t size() const { return entries_.size(); }
  [[nodiscard]] const std::vector<PcdSequenceEntry>& entries() const { return entries_; }
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  // Reads cloud i; errors name the file and its index.txt line.
  [[nodiscard]] PcdCloud load(std::size_t i) const;

 private:
  std::filesystem::path dir_;
  bool has_index_ = false;
  std::vector<PcdSequenceEntry> entries_;
};

}  // namespace coseek::datasets
