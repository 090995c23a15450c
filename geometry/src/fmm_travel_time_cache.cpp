#include <algorithm>

#include "coseek/geometry/travel_time_cache.hpp"

namespace coseek::geometry {
namespace {
bool same_sources(const FieldSources& a, const FieldSources& b) {
  if (a.points.size() != b.points.size() || !(a.cells == b.cells)) return false;
  for (std::size_t k = 0; k < a.points.size(); ++k) {
    if (a.points[k] != b.points[k]) return false;
  }
  return true;
}
}  // namespace

TravelTimeCache::TravelTimeCache(SpeedMap speeds, TravelTimeOptions options)
    : speeds_(std::move(speeds)), options_(std::move(options)) {}

void TravelTimeCache::set_source(const SourceKey& key, const FieldSources& sources) {
  auto it = entries_.find(key);
  if (it != entries_.end() && same_sources(it->second.sources, sources)) return;
  Entry& e = entries_[key];
  e.sources = sources;
  e.field.reset();
  e.pending.clear();
  stats_.fields = entries_.size();
}

void TravelTimeCache::remove(const SourceKey& key) {
  entries_.erase(key);
  stats_.fields = entries_.size();
}

void TravelTimeCache::apply(const std::vector<SpeedMap::Change>& changes) {
  const std::vector<std::size_t> changed = speeds_.apply(changes);
  if (changed.empty()) return;
  for (auto& [key, e] : entries_) {
    if (!e.field) continue;  // solved afresh on demand anyway
    // The field's own copy of the speeds must follow every change, even one it cannot feel now
    // (a later change may connect it), so changes are always queued; an unaffected field's
    // update only records the new speeds.
    if (!e.field->affected_by(changed)) ++stats_.skipped_updates;
    e.pending.insert(e.pending.end(), changed.begin(), changed.end());
  }
}

void TravelTimeCache::reset(const std::vector<Occupancy>& occupancy) {
  static_cast<void>(speeds_.set_occupancy(occupancy));
  entries_.clear();
  stats_ = TravelTimeCacheStats{};
}

const TravelTimeField* TravelTimeCache::field(const SourceKey& key) {
  auto it = entries_.find(key);
  if (it == entries_.end()) return nullptr;
  Entry& e = it->second;
  if (!e.field) {
    e.field.emplace(speeds_, e.sources, options_);
    ++stats_.fresh_solves;
  } else if (!e.pending.empty()) {
    std::sort(e.pending.begin(), e.pending.end());
    e.pending.erase(std::unique(e.pending.begin(), e.pending.end()), e.pending.end());
    e.field->update(speeds_, e.pending);
    e.pending.clear();
    ++stats_.incremental_updates;
  }
  return &*e.field;
}

double TravelTimeCache::travel_time(const SourceKey& key, const Eigen::Vector2d& to) {
  const TravelTimeField* f = field(key);
  return f ? f->time_at(to) : kInfiniteTime;
}

}  // namespace coseek::geometry
