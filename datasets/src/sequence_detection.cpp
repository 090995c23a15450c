#include "coseek/datasets/sequence_detection.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>

#include <nlohmann/json.hpp>

#include "coseek/core/stopwatch.hpp"
#include "coseek/datasets/map_sequence.hpp"

namespace coseek::datasets {
namespace {

nlohmann::ordered_json object_json(const perception::MappedObject& o) {
  return {{"kind", o.kind == perception::DetectionKind::kTarget ? std::string("apple")
                                                                : std::string(to_string(o.kind))},
          {"position", {o.position_world.x(), o.position_world.y(), o.position_world.z()}},
          {"observations", o.observations}};
}

}  // namespace

SequenceDetection::SequenceDetection(const SequenceDetectionOptions& options)
    : options_(options),
      pipeline_(options.map),
      tracker_(options.desks),
      detector_(options.colors),
      objects_(options.objects) {}

void SequenceDetection::run(const std::filesystem::path& dir,
                            const perception::MapProgress& progress) {
  // map_sequence integrates each frame, then calls the hook: the frame time here covers the
  // desks and targets (the mapping is timed by the pipeline's own statistics).
  truth_ = map_sequence(pipeline_, dir, progress,
                        [this](const perception::RgbdFrame& f) { after_frame(f, 0.0); });
  finish_detection();  // map_sequence finished the map
}

void SequenceDetection::integrate_frame(const perception::RgbdFrame& frame) {
  const auto t0 = std::chrono::steady_clock::now();
  pipeline_.integrate_frame(frame);
  after_frame(frame, ms_since(t0));
}

void SequenceDetection::after_frame(const perception::RgbdFrame& frame, double integrate_ms) {
  const auto t0 = std::chrono::steady_clock::now();
  TimelineEntry e;
  if (options_.track_desks && pipeline_.slice() != nullptr) {
    const double c0 = thread_cpu_ms();
    const auto d0 = std::chrono::steady_clock::now();
    tracker_.update(*pipeline_.slice(), pipeline_.voxel_map());
    e.desk_update_ms = ms_since(d0);
    e.desk_update_cpu_ms = thread_cpu_ms() - c0;
  }
  const std::size_t pixels = static_cast<std::size_t>(std::max(0, frame.intrinsics.width)) *
                             static_cast<std::size_t>(std::max(0, frame.intrinsics.height));
  // A frame without a colour image (depth-only data) has no targets to find.
  if (options_.detect_objects && pixels > 0 && frame.rgb.size() == 3 * pixels)
    objects_.add(detector_.detect(frame), frame.timestamp_s);
  e.frame = pipeline_.stats().frames;
  e.timestamp_s = frame.timestamp_s;
  for (const perception::Desk& d : tracker_.desks()) e.desks.push_back({d.id, d.area_m2});
  e.frontiers = pipeline_.frontiers().frontiers().size();
  for (const mapping::Frontier& f : pipeline_.frontiers().frontiers())
    e.frontier_cells += f.cells.size();
  e.objects = objects_.objects().size();
  e.frame_ms = integrate_ms + ms_since(t0);
  timeline_.push_back(std::move(e));
}

void SequenceDetection::finish() {
  pipeline_.finish();
  finish_detection();
}

void SequenceDetection::finish_detection() {
  if (pipeline_.slice() != nullptr) {
    if (!options_.track_desks) tracker_.recompute(*pipeline_.slice(), pipeline_.voxel_map().tree());
    tracker_.write_to(pipeline_.label_map());
  }
  object_desks_ =
      perception::assign_objects(objects_.objects(), tracker_.desks(), options_.assignment);
}

std::vector<DeskObjects> SequenceDetection::desks_with_objects() const {
  std::vector<DeskObjects> out;
  for (const perception::Desk& d : tracker_.desks()) {
    DeskObjects dw;
    dw.desk = d;
    for (std::size_t i = 0; i < object_desks_.size(); ++i)
      if (object_desks_[i] == d.id) dw.objects.push_back(objects_.objects()[i]);
    out.push_back(std::move(dw));
  }
  return out;
}

std::vector<perception::MappedObject> unassigned_objects(const SequenceDetection& detection) {
  std::vector<perception::MappedObject> out;
  const auto& objects = detection.objects().objects();
  for (std::size_t i = 0; i < detection.object_desks().size(); ++i)
    if (detection.object_desks()[i] == 0) out.push_back(objects[i]);
  return out;
}

std::string desks_to_json(const std::vector<DeskObjects>& desks,
                          const std::vector<perception::MappedObject>& unassigned) {
  nlohmann::ordered_json out;
  out["desks"] = nlohmann::ordered_json::array();
  for (const DeskObjects& dw : desks) {
    const perception::Desk& d = dw.desk;
    nlohmann::ordered_json polygon = nlohmann::ordered_json::array();
    for (const Eigen::Vector2d& p : d.polygon) polygon.push_back({p.x(), p.y()});
    nlohmann::ordered_json objects = nlohmann::ordered_json::array();
    for (const perception::MappedObject& o : dw.objects) objects.push_back(object_json(o));
    nlohmann::ordered_json j;
    j["id"] = d.id;
    j["polygon"] = polygon;
    j["top_height_m"] = d.top_height_m;
    j["area_m2"] = d.area_m2;
    j["confidence"] = d.confidence;
    j["objects"] = objects;
    out["desks"].push_back(std::move(j));
  }
  out["unassigned_objects"] = nlohmann::ordered_json::array();
  for (const perception::MappedObject& o : unassigned)
    out["unassigned_objects"].push_back(object_json(o));
  return out.dump(2) + "\n";
}

std::string timeline_to_jsonl(const std::vector<TimelineEntry>& timeline) {
  std::string s;
  for (const TimelineEntry& e : timeline) {
    nlohmann::ordered_json j;
    j["frame"] = e.frame;
    j["t"] = e.timestamp_s;
    j["desks"] = nlohmann::ordered_json::array();
    for (const TimelineEntry::DeskState& d : e.desks)
      j["desks"].push_back({{"id", d.id}, {"area_m2", d.area_m2}});
    j["frontiers"] = e.frontiers;
    j["frontier_cells"] = e.frontier_cells;
    j["objects"] = e.objects;
    s += j.dump() + "\n";
  }
  return s;
}

}  // namespace coseek::datasets
