#pragma once
// TUM RGB-D sequences (https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats), extended
// with planar laser scans, intrinsics and ground-truth labels. Layout of a sequence directory:
//
//   rgb/<timestamp>.png      8-bit RGB
//   depth/<timestamp>.png    16-bit, 5000 units per metre (0 = no reading), registered to rgb
//   labels/<timestamp>.png   optional 16-bit ground-truth labels (sim::Label)
//   rgb.txt, depth.txt       "# comment" header lines, then "timestamp filename"
//   labels.txt               optional, same format
//   groundtruth.txt          "timestamp tx ty tz qx qy qz qw": camera optical frame in the world
//   scans.txt                optional laser scans (format in docs/datasets.md and below)
//   intrinsics.yaml          optional (absent in the public TUM benchmark: defaults are used)
//
// Timestamps are seconds, printed with 6 decimals, so the same input gives identical files.
// Readers stream: opening a sequence reads the index files only; images are decoded per frame.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coseek/mapping/laser_scan.hpp"
#include "coseek/perception/rgbd_frame.hpp"

namespace coseek::datasets {

inline constexpr double kTumDepthScale = 5000.0;  // depth PNG units per metre

// The intrinsics of the public TUM RGB-D benchmark's ROS default calibration (used when a
// sequence has no intrinsics.yaml and the caller gives none).
[[nodiscard]] perception::CameraIntrinsics tum_default_intrinsics();

// "%.6f": the timestamp as written in index files and file names.
[[nodiscard]] std::string format_timestamp(double timestamp_s);

// ---------------------------------------------------------------------------------------------
// Encoding (PNG bytes). Encoding is a pure function of the frame, so frames can be encoded in
// parallel and the bytes are the same at any thread count.

struct EncodedFrame {
  double timestamp_s = 0.0;
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  std::string rgb_png;
  std::string depth_png;
  std::string labels_png;  // empty when labels are not written
};

// Encodes rgb (8-bit RGB), depth (16-bit, round(depth_m * 5000), clamped to 65535; non-finite
// and non-positive depths become 0) and, when `with_labels` and the frame has them, labels.
[[nodiscard]] EncodedFrame encode_frame(const perception::RgbdFrame& frame, bool with_labels);

// Decoders used by the reader; `source` names the file in error messages.
[[nodiscard]] std::vector<std::uint8_t> decode_rgb_png(const std::string& bytes,
                                                       const std::string& source, int& width,
                                                       int& height);
[[nodiscard]] std::vector<float> decode_depth_png(const std::string& bytes,
                                                  const std::string& source, double depth_scale,
                                                  int& width, int& height);
[[nodiscard]] std::vector<std::uint16_t> decode_labels_png(const std::string& bytes,
                                                           const std::string& source, int& width,
                                                           int& height);

// ---------------------------------------------------------------------------------------------
// Writing

struct TumWriterOptions {
  bool write_labels = false;  // labels/ and labels.txt (frames without labels are rejected)
  std::string description;    // one comment line in the index files' header
};

// Writes a sequence into `dir` (created if missing). Image files are written as frames arrive;
// scans are streamed to scans.txt; the index files and intrinsics.yaml are written by finish().
// The caller makes the directory as a whole atomic (StagedDirectory).
class TumWriter {
 public:
  TumWriter(std::filesystem::path dir, perception::CameraIntrinsics intrinsics,
            TumWriterOptions options = {});
  ~TumWriter();
  TumWriter(const TumWriter&) = delete;
  TumWriter& operator=(const TumWriter&) = delete;

  void add_frame(const perception::RgbdFrame& frame);
  void add_encoded(const EncodedFrame& frame);
  void add_scan(const mapping::LaserScan& scan);
  // Writes rgb.txt, depth.txt, (labels.txt), groundtruth.txt, intrinsics.yaml and closes
  // scans.txt (written even when empty, with its header).
  void finish();

  [[nodiscard]] std::size_t frame_count() const { return frames_.size(); }
  [[nodiscard]] std::size_t scan_count() const { return scan_count_; }

 private:
  struct FrameRecord {
    std::string stamp;
    Eigen::Isometry3d world_T_camera;
  };
  std::filesystem::path dir_;
  perception::CameraIntrinsics intrinsics_;
  TumWriterOptions options_;
  std::vector<FrameRecord> frames_;
  std::unique_ptr<std::ofstream> scans_;
  std::size_t scan_count_ = 0;
  bool finished_ = false;
};

// One "timestamp tx ty tz qx qy qz qw" line.
[[nodiscard]] std::string format_pose_line(double timestamp_s, const Eigen::Isometry3d& pose);
// One scans.txt line (no newline).
[[nodiscard]] std::string format_scan_line(const mapping::LaserScan& scan);
// intrinsics.yaml text.
[[nodiscard]] std::string intrinsics_yaml(const perception::CameraIntrinsics& intrinsics);

// ---------------------------------------------------------------------------------------------
// Reading

struct StampedFile {
  double timestamp_s = 0.0;
  std::string file;  // relative to the sequence directory
  int line = 0;      // line in the index file (1-based)
};

struct StampedPose {
  double timestamp_s = 0.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  int line = 0;
};

// Reads a TUM index file ("timestamp filename" after '#' comment lines; blank lines skipped).
// Throws coseek::Error "FILE:LINE: problem" on a malformed line.
[[nodiscard]] std::vector<StampedFile> read_index_file(const std::filesystem::path& path);
// Reads groundtruth.txt; quaternions are normalised; lines need not be sorted.
[[nodiscard]] std::vector<StampedPose> read_groundtruth(const std::filesystem::path& path);
// Reads intrinsics.yaml; `depth_scale` (when given) receives the file's depth_scale (default 5000).
// Throws "FILE:LINE:COLUMN: problem" on an unknown key or a bad value.
[[nodiscard]] perception::CameraIntrinsics read_intrinsics_yaml(const std::filesystem::path& path,
                                                                double* depth_scale = nullptr);

// The TUM associate.py rule: candidate pairs with |a - b| < max_dt_s, taken closest first, each
// element used at most once; the result is sorted by `a`. Returns index pairs (i into a, j into b).
[[nodiscard]] std::vector<std::pair<std::size_t, std::size_t>> associate_timestamps(
    const std::vector<double>& a, const std::vector<double>& b, double max_dt_s);

// Pose at `timestamp_s` from samples sorted by time: linear in translation, slerp in rotation.
// std::nullopt outside [first, last] sample time, or when the bracketing samples are more than
// max_gap_s apart (a gap in the ground truth is not bridged).
[[nodiscard]] std::optional<Eigen::Isometry3d> interpolate_pose(
    const std::vector<StampedPose>& sorted_samples, double timestamp_s, double max_gap_s);

// Streams scans.txt: calls `on_scan` per line. Throws "FILE:LINE: problem" on a bad line.
void for_each_scan(const std::filesystem::path& path,
                   const std::function<void(const mapping::LaserScan&)>& on_scan);
[[nodiscard]] std::vector<mapping::LaserScan> read_scans(const std::filesystem::path& path);

struct TumReadOptions {
  // Overrides intrinsics.yaml (and the TUM defaults when the file is absent).
  std::optional<perception::CameraIntrinsics> intrinsics;
  double max_association_dt_s = 0.02;  // rgb <-> depth (associate.py's default)
  double max_pose_gap_s = 1.0;         // see interpolate_pose()
  // Frames without a ground-truth pose are skipped (and counted) unless this is false; then they
  // are kept with world_T_camera = std::nullopt.
  bool require_pose = true;
  bool load_labels = true;  // decode labels/ when the sequence has labels.txt
};

struct TumFrameInfo {
  StampedFile rgb;
  StampedFile depth;
  std::optional<StampedFile> labels;
  std::optional<Eigen::Isometry3d> world_T_camera;  // at the depth timestamp
};

class TumSequence {
 public:
  // Reads the index files and ground truth of the sequence in `dir`; no image is decoded yet.
  [[nodiscard]] static TumSequence open(const std::filesystem::path& dir,
                                        const TumReadOptions& options = {});

  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  [[nodiscard]] std::size_t size() const { return frames_.size(); }
  [[nodiscard]] const std::vector<TumFrameInfo>& frames() const { return frames_; }
  [[nodiscard]] const perception::CameraIntrinsics& intrinsics() const { return intrinsics_; }
  [[nodiscard]] bool has_intrinsics_file() const { return has_intrinsics_file_; }
  [[nodiscard]] double depth_scale() const { return depth_scale_; }
  [[nodiscard]] const std::vector<StampedPose>& groundtruth() const { return groundtruth_; }
  [[nodiscard]] bool has_scans() const;
  [[nodiscard]] std::filesystem::path scans_path() const { return dir_ / "scans.txt"; }

  // Associated frames dropped because they have no pose (require_pose) and images left unpaired.
  [[nodiscard]] std::size_t skipped_without_pose() const { return skipped_without_pose_; }
  [[nodiscard]] std::size_t unmatched_rgb() const { return unmatched_rgb_; }
  [[nodiscard]] std::size_t unmatched_depth() const { return unmatched_depth_; }

  // Decodes frame i: timestamp = depth timestamp, depth in metres (0 stays 0), rgb, labels when
  // present. The pose is identity for a frame kept without one. Throws coseek::Error naming the
  // image and the index line for a missing, corrupt or mis-sized image.
  [[nodiscard]] perception::RgbdFrame load(std::size_t i) const;

 private:
  std::filesystem::path dir_;
  TumReadOptions options_;
  perception::CameraIntrinsics intrinsics_;
  bool has_intrinsics_file_ = false;
  double depth_scale_ = kTumDepthScale;
  std::vector<StampedPose> groundtruth_;
  std::vector<TumFrameInfo> frames_;
  std::size_t skipped_without_pose_ = 0;
  std::size_t unmatched_rgb_ = 0;
  std::size_t unmatched_depth_ = 0;
};

}  // namespace coseek::datasets
