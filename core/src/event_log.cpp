#include "coseek/core/event_log.hpp"

#include <stdexcept>

#include <nlohmann/json.hpp>

namespace coseek {

void EventLog::add(double time_s, std::string_view agent, std::string_view type,
                   const std::string& fields_json) {
  const nlohmann::ordered_json fields = nlohmann::ordered_json::parse(fields_json);
  if (!fields.is_object()) throw std::invalid_argument("event fields must be a JSON object");
  nlohmann::ordered_json line;
  line["t"] = time_s;
  line["agent"] = std::string(agent);
  line["type"] = std::string(type);
  for (const auto& [key, value] : fields.items()) line[key] = value;
  lines_.push_back(line.dump());
}

void EventLog::add(double time_s, std::string_view agent, std::string_view type,
                   const nlohmann::json& fields) {
  add_object(time_s, agent, type, fields);
}

void EventLog::add(double time_s, std::string_view agent, std::string_view type,
                   const nlohmann::ordered_json& fields) {
  add_object(time_s, agent, type, fields);
}

template <typename Json>
void EventLog::add_object(double time_s, std::string_view agent, std::string_view type,
                          const Json& fields) {
  if (!fields.is_object()) throw std::invalid_argument("event fields must be a JSON object");
  // A field named like the line's own members replaces it in place: the general path.
  if (fields.contains("t") || fields.contains("agent") || fields.contains("type")) {
    add(time_s, agent, type, fields.dump());
    return;
  }
  nlohmann::ordered_json head;
  head["t"] = time_s;
  head["agent"] = std::string(agent);
  head["type"] = std::string(type);
  std::string line = head.dump();
  if (!fields.empty()) {
    // The members of the object's compact dump, which parsing and dumping again reproduces.
    const std::string members = fields.dump();
    line.back() = ',';
    line.append(members, 1, std::string::npos);
  }
  lines_.push_back(std::move(line));
}

std::string EventLog::text() const {
  std::string out;
  for (const std::string& l : lines_) {
    out += l;
    out += '\n';
  }
  return out;
}

}  // namespace coseek
