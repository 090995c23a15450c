#pragma once
// The event log of a search run (events.jsonl): one JSON object per line, in the order the events
// happened: {"t": seconds, "agent": "robot"|"person"|"world", "type": ..., <fields>}. Agents pass
// their fields as a JSON object, or serialised.

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace coseek {

class EventLog {
 public:
  // `fields_json` is a serialised JSON object ("{}" for none); its members follow t, agent, type.
  // Throws std::invalid_argument when it is not an object.
  void add(double time_s, std::string_view agent, std::string_view type,
           const std::string& fields_json = "{}");
  // The same for an object: the line is the same as for fields.dump(), without parsing it again.
  void add(double time_s, std::string_view agent, std::string_view type,
           const nlohmann::json& fields);
  void add(double time_s, std::string_view agent, std::string_view type,
           const nlohmann::ordered_json& fields);
  [[nodiscard]] const std::vector<std::string>& lines() const { return lines_; }
  [[nodiscard]] std::size_t size() const { return lines_.size(); }
  // Every line followed by '\n'.
  [[nodiscard]] std::string text() const;

 private:
  template <typename Json>
  void add_object(double time_s, std::string_view agent, std::string_view type, const Json& fields);
  std::vector<std::string> lines_;
};

}  // namespace coseek
