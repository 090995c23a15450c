#include "coseek/sim/event_log.hpp"

#include <stdexcept>

#include <nlohmann/json.hpp>

namespace coseek::sim {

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

std::string EventLog::text() const {
  std::string out;
  for (const std::string& l : lines_) {
    out += l;
    out += '\n';
  }
  return out;
}

}  // namespace coseek::sim
