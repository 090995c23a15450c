#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "coseek/core/event_log.hpp"

namespace coseek {
namespace {

// An object's line is the line of its serialised form (which add() parses and dumps again):
// nested objects and arrays, doubles that print with many digits or an exponent, -0, NaN and
// infinity (null), the integer limits, strings with quotes, escapes, control and non-ASCII
// characters, an empty object, insertion-ordered objects, and fields named like the line's own
// members (which replace them in place).
TEST(EventLog, ObjectsGiveTheLinesOfTheirSerialisedForm) {
  using nlohmann::json;
  using nlohmann::ordered_json;
  const std::string text = "quote \" backslash \\ tab \t bell \x07 \xc3\xa9t\xc3\xa9 \xe2\x82\xac";
  const json sorted = {{"zeta", 0.1},
                       {"alpha", {{"b", {1, 2.5, -3}}, {"a", nullptr}}},
                       {"tiny", 1e-7},
                       {"huge", 1.2345678901234567e300},
                       {"neg_zero", -0.0},
                       {"nan", std::numeric_limits<double>::quiet_NaN()},
                       {"inf", std::numeric_limits<double>::infinity()},
                       {"u64", std::numeric_limits<std::uint64_t>::max()},
                       {"i64", std::numeric_limits<std::int64_t>::min()},
                       {"third", 1.0 / 3.0},
                       {"whole", 2.0},
                       {"flag", false},
                       {"text", text},
                       {"list", json::array({json::object(), json::array(), "x"})}};
  ordered_json ordered;
  ordered["z"] = 1;
  ordered["a"] = {{"y", 0.30000000000000004}, {"b", "two"}};
  ordered["m"] = json::array({3, 2, 1});
  const json clash = {{"type", "other"}, {"t", 7}, {"extra", 1}};
  const json empty = json::object();
  EventLog by_object, by_text;
  by_object.add(1.25, "robot", "a", sorted);
  by_text.add(1.25, "robot", "a", sorted.dump());
  by_object.add(2.0, "person", "b", ordered);
  by_text.add(2.0, "person", "b", ordered.dump());
  by_object.add(3.125, "world", "c", clash);
  by_text.add(3.125, "world", "c", clash.dump());
  by_object.add(0.1, "world", "d", empty);
  by_text.add(0.1, "world", "d", empty.dump());
  ASSERT_EQ(by_object.size(), 4u);
  EXPECT_EQ(by_object.lines(), by_text.lines());
  EXPECT_EQ(by_object.text(), by_text.text());
  // The insertion order is kept, the clash replaced in place.
  EXPECT_EQ(by_object.lines()[1].rfind(R"({"t":2.0,"agent":"person","type":"b","z":1,"a":)", 0),
            0u);
  EXPECT_EQ(by_object.lines()[2], R"({"t":7,"agent":"world","type":"other","extra":1})");
  EXPECT_EQ(by_object.lines()[3], R"({"t":0.1,"agent":"world","type":"d"})");
  EXPECT_THROW(by_object.add(0.0, "robot", "x", json::array({1})), std::invalid_argument);
  EXPECT_THROW(by_object.add(0.0, "robot", "x", ordered_json(5)), std::invalid_argument);
}

}  // namespace
}  // namespace coseek
