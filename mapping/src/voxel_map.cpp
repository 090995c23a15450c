#include "coseek/mapping/voxel_map.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "coseek/geometry/atomic_file.hpp"
#include "coseek/geometry/error.hpp"
#include "voxel_map_keys.hpp"

namespace coseek::mapping {

using detail::FlatKeySet;

namespace {

// One voxel update of a frame, in Morton order.
struct Update {
  std::uint64_t morton;
  octomap::OcTreeKey key;
  bool hit;
};

constexpr unsigned kTreeDepth = 16;

}  // namespace

struct VoxelMap::Scratch {
  FlatKeySet occupied;
  FlatKeySet free;
  FlatKeySet truncated;  // endpoint voxels of rays cut at max range
  std::vector<octomap::point3d> targets;
  octomap::KeyRay ray;
  std::vector<Update> updates;
};

namespace {

// Applies sorted, distinct-key updates below `node` (at `depth`, root 0) exactly as a sequence of
// OcTree::updateNode(key, hit, lazy_eval = false) calls would leave the leaves: one log-odds
// addition with clamping per key, expansion of pruned nodes, inner nodes set to the maximum of
// their children, collapsible nodes pruned. Records state changes.
class BatchUpdater {
 public:
  BatchUpdater(octomap::OcTree& tree, std::vector<VoxelChange>& changes)
      : tree_(tree),
        changes_(changes),
        hit_(tree.getProbHitLog()),
        miss_(tree.getProbMissLog()),
        min_(tree.getClampingThresMinLog()),
        max_(tree.getClampingThresMaxLog()) {}

  void apply(octomap::OcTreeNode* node, bool just_created, unsigned depth, const Update* begin,
             const Update* end) {
    if (depth == kTreeDepth) {
      apply_leaf(node, just_created, *begin);
      return;
    }
    if (!just_created && !tree_.nodeHasChildren(node)) {
      // A pruned leaf covering all these keys: updateNode() returns early for keys already
      // clamped in the update's direction; expand only if some key changes.
      const float v = node->getLogOdds();
      const bool any_change =
          std::any_of(begin, end, [&](const Update& u) { return u.hit ? v < max_ : v > min_; });
      if (!any_change) return;
      tree_.expandNode(node);
    }
    const unsigned shift = 3 * (kTreeDepth - 1 - depth);
    const Update* it = begin;
    while (it != end) {
      const unsigned pos = static_cast<unsigned>((it->morton >> shift) & 7);
      const Update* group_end = it + 1;
      while (group_end != end && ((group_end->morton >> shift) & 7) == pos) ++group_end;
      bool created = false;
      if (!tree_.nodeChildExists(node, pos)) {
        tree_.createNodeChild(node, pos);
        created = true;
      }
      apply(tree_.getNodeChild(node, pos), created, depth + 1, it, group_end);
      it = group_end;
    }
    if (!tree_.pruneNode(node)) node->updateOccupancyChildren();
  }

 private:
  void apply_leaf(octomap::OcTreeNode* leaf, bool just_created, const Update& u) {
    const VoxelState before = just_created ? VoxelState::kUnknown : classify(tree_, leaf);
    if (!just_created) {
      const float v = leaf->getLogOdds();
      if (u.hit ? v >= max_ : v <= min_) return;  // updateNode's early abort
    }
    tree_.updateNodeLogOdds(leaf, u.hit ? hit_ : miss_);
    const VoxelState after = classify(tree_, leaf);
    if (after != before) changes_.push_back({u.key, before, after});
  }

  octomap::OcTree& tree_;
  std::vector<VoxelChange>& changes_;
  float hit_, miss_, min_, max_;
};

}  // namespace

VoxelMap::VoxelMap(const VoxelMapOptions& options)
    : options_(options),
      tree_(std::make_unique<octomap::OcTree>(options.resolution_m)),
      scratch_(std::make_unique<Scratch>()) {
  if (!(options.resolution_m > 0.0)) throw Error("voxel map: resolution_m must be positive");
  apply_sensor_model();
}

VoxelMap::VoxelMap(std::unique_ptr<octomap::OcTree> tree, const VoxelMapOptions& options)
    : options_(options), tree_(std::move(tree)), scratch_(std::make_unique<Scratch>()) {
  options_.resolution_m = tree_->getResolution();
  apply_sensor_model();
}

VoxelMap::~VoxelMap() = default;
VoxelMap::VoxelMap(VoxelMap&&) noexcept = default;
VoxelMap& VoxelMap::operator=(VoxelMap&&) noexcept = default;

void VoxelMap::apply_sensor_model() {
  tree_->setProbHit(options_.prob_hit);
  tree_->setProbMiss(options_.prob_miss);
  tree_->setClampingThresMin(options_.clamping_min);
  tree_->setClampingThresMax(options_.clamping_max);
  tree_->setOccupancyThres(options_.occupancy_threshold);
}

IntegrationStats VoxelMap::integrate(const std::vector<Eigen::Vector3f>& points_world,
                                     const Eigen::Vector3d& sensor_origin_world) {
  IntegrationStats stats;
  stats.points_in = points_world.size();
  changes_.clear();
  Scratch& s = *scratch_;
  s.occupied.clear();
  s.free.clear();
  s.truncated.clear();
  s.targets.clear();
  s.updates.clear();

  const octomap::point3d origin(static_cast<float>(sensor_origin_world.x()),
                                static_cast<float>(sensor_origin_world.y()),
                                static_cast<float>(sensor_origin_world.z()));
  const double max_range = options_.max_range_m;
  const bool per_point = options_.ray_casting == RayCasting::kPerPoint;

  // Endpoints: the same tests and arithmetic (float point3d) as OcTree::computeUpdate.
  octomap::OcTreeKey key;
  for (const Eigen::Vector3f& q : points_world) {
    if (!q.allFinite()) {
      ++stats.dropped_nonfinite;
      continue;
    }
    const octomap::point3d p(q.x(), q.y(), q.z());
    if (max_range < 0.0 || (p - origin).norm() <= max_range) {
      if (!tree_->coordToKeyChecked(p, key)) {
        ++stats.dropped_outside_map;
        continue;
      }
      const bool new_voxel = s.occupied.insert(detail::pack(key));
      if (per_point || new_voxel) s.targets.push_back(p);
    } else {
      ++stats.beyond_max_range;
      const octomap::point3d end =
          origin + (p - origin).normalized() * static_cast<float>(max_range);
      if (!tree_->coordToKeyChecked(end, key)) {
        ++stats.dropped_outside_map;
        continue;
      }
      if (s.truncated.insert(detail::pack(key)) || per_point) s.targets.push_back(end);
    }
  }

  // Free space: discrete rays (the OcTree's own DDA) from the origin to each target.
  for (const octomap::point3d& target : s.targets) {
    if (!tree_->computeRayKeys(origin, target, s.ray)) continue;
    ++stats.rays_cast;
    for (const octomap::OcTreeKey& k : s.ray) s.free.insert(detail::pack(k));
  }

  // Occupied wins over free, as in insertPointCloud.
  for (std::uint64_t packed : s.free.keys()) {
    if (s.occupied.contains(packed)) continue;
    const octomap::OcTreeKey k = detail::unpack(packed);
    s.updates.push_back({detail::morton(k), k, false});
  }
  stats.free_updates = s.updates.size();
  for (std::uint64_t packed : s.occupied.keys()) {
    const octomap::OcTreeKey k = detail::unpack(packed);
    s.updates.push_back({detail::morton(k), k, true});
  }
  stats.occupied_updates = s.occupied.size();
  if (s.updates.empty()) return stats;
  std::sort(s.updates.begin(), s.updates.end(),
            [](const Update& a, const Update& b) { return a.morton < b.morton; });

  const Update* begin = s.updates.data();
  const Update* end = begin + s.updates.size();
  if (tree_->getRoot() == nullptr) {
    // The root can only be created by updateNode(): let it apply the first update.
    tree_->updateNode(begin->key, begin->hit, false);
    changes_.push_back({begin->key, VoxelState::kUnknown, state(begin->key)});
    ++begin;
  }
  if (begin != end) BatchUpdater(*tree_, changes_).apply(tree_->getRoot(), false, 0, begin, end);
  stats.state_changes = changes_.size();
  return stats;
}

VoxelState VoxelMap::state(const octomap::OcTreeKey& key) const {
  return classify(*tree_, tree_->search(key));
}

VoxelState VoxelMap::state_at(const Eigen::Vector3d& point_world) const {
  octomap::OcTreeKey key;
  if (!tree_->coordToKeyChecked(point_world.x(), point_world.y(), point_world.z(), key)) {
    return VoxelState::kUnknown;
  }
  return state(key);
}

// ---------------------------------------------------------------------------------------------
// Files

namespace {

enum class FileKind { kBinary, kFull };

FileKind kind_of(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".bt") return FileKind::kBinary;
  if (ext == ".ot") return FileKind::kFull;
  throw Error::in_file(path.string(),
                       "unknown voxel map extension '" + ext + "' (expected .bt or .ot)");
}

// Walks the node stream of a .bt (2 bytes per inner node) or .ot (4-byte value + child mask per
// node) file without building anything, so that a truncated or corrupt file is reported instead
// of being handed to OctoMap's reader, which does not check for the end of its input.
class NodeStreamCheck {
 public:
  NodeStreamCheck(const std::string& bytes, std::size_t pos, FileKind kind)
      : bytes_(bytes), pos_(pos), kind_(kind) {}

  // Returns the number of nodes, or an error message.
  bool run(std::size_t& nodes, std::string& problem) {
    nodes_ = 1;
    if (!node(0, problem)) return false;
    nodes = nodes_;
    return true;
  }
  [[nodiscard]] std::size_t end() const { return pos_; }

 private:
  bool node(unsigned depth, std::string& problem) {
    if (kind_ == FileKind::kBinary) {
      if (pos_ + 2 > bytes_.size()) return truncated(problem);
      const auto b0 = static_cast<unsigned char>(bytes_[pos_]);
      const auto b1 = static_cast<unsigned char>(bytes_[pos_ + 1]);
      pos_ += 2;
      const unsigned bits = b0 | (b1 << 8);
      for (unsigned i = 0; i < 8; ++i) {
        const unsigned c = (bits >> (2 * i)) & 3;
        if (c != 0) ++nodes_;
        if (c != 3) continue;
        if (depth + 1 >= kTreeDepth) return deep(problem);
        if (!node(depth + 1, problem)) return false;
      }
      return true;
    }
    if (pos_ + 5 > bytes_.size()) return truncated(problem);
    const auto mask = static_cast<unsigned char>(bytes_[pos_ + 4]);
    pos_ += 5;
    for (unsigned i = 0; i < 8; ++i) {
      if (!(mask & (1u << i))) continue;
      ++nodes_;
      if (depth + 1 > kTreeDepth) return deep(problem);
      if (!node(depth + 1, problem)) return false;
    }
    return true;
  }
  bool truncated(std::string& problem) {
    problem = "truncated octree data (ends inside node " + std::to_string(nodes_) + ", byte " +
              std::to_string(bytes_.size()) + ")";
    return false;
  }
  static bool deep(std::string& problem) {
    problem = "corrupt octree data (nodes nested deeper than 16 levels)";
    return false;
  }

  const std::string& bytes_;
  std::size_t pos_;
  FileKind kind_;
  std::size_t nodes_ = 0;
};

}  // namespace

void VoxelMap::save(const std::filesystem::path& path) const {
  const FileKind kind = kind_of(path);
  write_file_atomically(
      path,
      [&](std::ostream& out) {
        const bool ok =
            kind == FileKind::kBinary ? tree_->writeBinaryConst(out) : tree_->write(out);
        if (!ok || !out) throw Error::in_file(path.string(), "cannot write the voxel map");
      },
      /*binary=*/true);
}

VoxelMap VoxelMap::load(const std::filesystem::path& path, const VoxelMapOptions& options) {
  const std::string name = path.string();
  const FileKind kind = kind_of(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::in_file(name, "cannot open the voxel map");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  // Header: a magic first line, then "#" comments and "id", "size", "res" lines up to "data".
  const std::string magic =
      kind == FileKind::kBinary ? "# Octomap OcTree binary file" : "# Octomap OcTree file";
  std::size_t pos = 0;
  int line_no = 0;
  auto next_line = [&](std::string& line) {
    if (pos >= bytes.size()) return false;
    std::size_t nl = bytes.find('\n', pos);
    if (nl == std::string::npos) nl = bytes.size();
    line = bytes.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = std::min(bytes.size(), nl + 1);
    ++line_no;
    return true;
  };
  std::string line;
  if (!next_line(line) || line.rfind(magic, 0) != 0) {
    throw Error::at_line(name, 1,
                         "not an OctoMap " +
                             std::string(kind == FileKind::kBinary ? ".bt" : ".ot") +
                             " file (expected '" + magic + "')");
  }
  std::string id;
  long long size = -1;
  double res = 0.0;
  bool data = false;
  while (next_line(line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string token;
    words >> token;
    if (token == "data") {
      data = true;
      break;
    }
    if (token == "id") {
      words >> id;
    } else if (token == "size") {
      words >> size;
    } else if (token == "res") {
      words >> res;
    } else {
      throw Error::at_line(name, line_no, "unexpected header line '" + line + "'");
    }
    if (words.fail()) throw Error::at_line(name, line_no, "bad header line '" + line + "'");
  }
  if (!data) throw Error::in_file(name, "truncated header (no 'data' line)");
  if (id != "OcTree") {
    throw Error::in_file(name, "octree type '" + id + "' is not supported (expected OcTree)");
  }
  if (!(res > 0.0)) throw Error::in_file(name, "missing or invalid resolution ('res')");

  const std::size_t data_begin = pos;
  std::size_t nodes = 0;
  if (data_begin < bytes.size() || size != 0) {
    NodeStreamCheck check(bytes, data_begin, kind);
    std::string problem;
    if (!check.run(nodes, problem)) throw Error::in_file(name, problem);
    if (size >= 0 && static_cast<long long>(nodes) != size) {
      throw Error::in_file(name, "octree data holds " + std::to_string(nodes) +
                                     " nodes, the header says " + std::to_string(size));
    }
  }

  auto tree = std::make_unique<octomap::OcTree>(res);
  std::istringstream stream(bytes);
  if (kind == FileKind::kBinary) {
    if (!tree->readBinary(stream)) throw Error::in_file(name, "OctoMap could not read the file");
  } else {
    stream.seekg(static_cast<std::streamoff>(data_begin));
    if (nodes > 0) tree->readData(stream);
    if (!stream || tree->size() != nodes) {
      throw Error::in_file(name, "OctoMap could not read the octree data");
    }
  }
  return VoxelMap(std::move(tree), options);
}

}  // namespace coseek::mapping
