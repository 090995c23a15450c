#pragma once
// Travel-time fields kept per source (a desk, a frontier, an agent), so any travel time is a
// lookup. Map changes go to the one shared speed map; each field is updated incrementally and
// lazily, when next asked for; an update that cannot reach a field's wave costs only the record.

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "coseek/geometry/travel_time_field.hpp"

namespace coseek::geometry {

enum class SourceKind : std::uint8_t { kDesk = 0, kFrontier = 1, kAgent = 2, kOther = 3 };

struct SourceKey {
  SourceKind kind = SourceKind::kOther;
  int id = 0;
  friend bool operator<(const SourceKey& a, const SourceKey& b) {
    return a.kind != b.kind ? a.kind < b.kind : a.id < b.id;
  }
  friend bool operator==(const SourceKey& a, const SourceKey& b) {
    return a.kind == b.kind && a.id == b.id;
  }
};

struct TravelTimeCacheStats {
  std::size_t fields = 0;
  std::size_t fresh_solves = 0;
  std::size_t incremental_updates = 0;
  std::size_t skipped_updates = 0;  // (field, change) pairs that could not alter the field
};

class TravelTimeCache {
 public:
  explicit TravelTimeCache(SpeedMap speeds, TravelTimeOptions options = {});

  [[nodiscard]] const SpeedMap& speeds() const { return speeds_; }

  // Sets (or replaces) the sources of a key. Unchanged sources keep the field; changed ones (an
  // agent that moved, a desk outline that grew) are solved afresh when next asked for.
  void set_source(const SourceKey& key, const FieldSources& sources);
  void remove(const SourceKey& key);
  [[nodiscard]] bool contains(const SourceKey& key) const { return entries_.count(key) > 0; }

  // Applies occupancy changes to the shared speed map and marks the fields they can affect.
  void apply(const std::vector<SpeedMap::Change>& changes);
  // Replaces the speed map's whole occupancy (same grid) and forgets every source, field and
  // statistic: the same state as a new cache on the new occupancy, without rebuilding the speed
  // map's arrays (it follows the changed cells).
  void reset(const std::vector<Occupancy>& occupancy);

  // The up-to-date field of a key (solved or updated now if needed); nullptr for unknown keys.
  const TravelTimeField* field(const SourceKey& key);
  // Travel time from the key's sources to a world point (s); kInfiniteTime when unreachable or
  // the key is unknown.
  [[nodiscard]] double travel_time(const SourceKey& key, const Eigen::Vector2d& to);

  [[nodiscard]] const TravelTimeCacheStats& stats() const { return stats_; }

 private:
  struct Entry {
    FieldSources sources;
    std::optional<TravelTimeField> field;  // nullopt: not solved yet
    std::vector<std::size_t> pending;      // changed cells not yet applied
  };

  SpeedMap speeds_;
  TravelTimeOptions options_;
  std::map<SourceKey, Entry> entries_;
  TravelTimeCacheStats stats_;
};

}  // namespace coseek::geometry
