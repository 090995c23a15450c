// Scenario files: parsing, validation with FILE:LINE:COLUMN, the JSON answers, and the
// `coseek reason` command end to end on the shipped scenarios.

#include "coseek/reasoning/scenario.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "coseek/core/error.hpp"

namespace coseek::reasoning {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* kMinimal = R"(desks:
  - {id: 1, centre: [2.0, 0.0]}
observations:
  - {position: [0.0, 0.0], time_s: 0.0}
  - {position: [4.0, 0.0], time_s: 6.0}
estimation: {desk_search_time_s: 2.0}
)";

std::string error_of(const std::string& text) {
  try {
    (void)parse_scenario(text, "s.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, ParsesAndReasonsOnAMinimalFile) {
  const Scenario s = parse_scenario(kMinimal, "s.yaml");
  ASSERT_EQ(s.desks.size(), 1u);
  ASSERT_EQ(s.observations.size(), 2u);
  EXPECT_DOUBLE_EQ(s.estimation.desk_search_time_s, 2.0);
  const json j = json::parse(reason_about(s));
  // Straight lines at 1 m/s: 2 + 2 (search) + 2 = 6 s, exactly the elapsed time; the direct route
  // (4 s) is 33 % short.
  ASSERT_EQ(j["estimation"]["candidates"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["estimation"]["candidates"][0]["travel_time_s"].get<double>(), 6.0);
  EXPECT_EQ(j["estimation"]["candidates"][0]["stops"][0]["id"], 1);
  EXPECT_TRUE(j["question"]["question"].is_null());
  EXPECT_EQ(j["question"]["estimation_reason"]["rule"], "unique-candidate");
  EXPECT_TRUE(j["answer"].is_null());
  // Deterministic text.
  EXPECT_EQ(reason_about(s), reason_about(parse_scenario(kMinimal, "s.yaml")));
}

TEST(Scenario, ErrorsNameLineAndColumn) {
  EXPECT_EQ(
      error_of(std::string(kMinimal) + "polcy: thesis\n"),
      "s.yaml:7:1: unknown key 'polcy' in the scenario (expected one of: answer, desks, "
      "estimation, frontiers, map, min_stays, now_s, observations, person_question, planning, "
      "policy, prediction, question, robot, travel_times, walking_speed_mps)");
  EXPECT_EQ(error_of(std::string(kMinimal) + "policy: sometimes\n"),
            "s.yaml:7:9: unknown policy 'sometimes' (never, thesis)");
  EXPECT_EQ(error_of("observations:\n  - {position: [0, x], time_s: 0}\n"),
            "s.yaml:2:20: position y must be a number, got 'x'");
  EXPECT_EQ(error_of("observations:\n  - {position: [0, 0]}\n"),
            "s.yaml:2:5: an observation needs 'time_s'");
  EXPECT_EQ(error_of("observations:\n  - {position: [0, 0], time_s: 1}\n"
                     "  - {position: [0, 0], time_s: 1}\n"),
            "s.yaml:3:32: observation times must increase");
  EXPECT_EQ(
      error_of(std::string(kMinimal) + "travel_times:\n  - {from: desk 9, to: desk 1, s: 1}\n"),
      "s.yaml:8:12: from: no desk with id 9");
  EXPECT_EQ(error_of(std::string(kMinimal) + "answer: maybe\n"),
            "s.yaml:7:9: answer must be yes, no or {pointed_deg: ANGLE}, got 'maybe'");
  EXPECT_EQ(error_of("desks: [\n"), error_of("desks: [\n"));
  EXPECT_EQ(error_of("desks: [\n").rfind("s.yaml:", 0), 0u);
  EXPECT_EQ(error_of("desks: []\n"), "s.yaml:1:1: the scenario needs 'observations'");
  EXPECT_EQ(error_of("- 1\n"), "s.yaml: a scenario must be a YAML mapping");
}

struct CommandRun {
  int exit_code = -1;
  std::string out;
};

CommandRun run(const std::string& args) {
  const std::string cmd = std::string(COSEEK_BIN) + " " + args;
  CommandRun r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string shipped(const std::string& name) {
  return std::string(COSEEK_SOURCE_DIR) + "/datasets/scenarios/" + name;
}

std::vector<int> stop_ids(const json& candidate) {
  std::vector<int> ids;
  for (const auto& s : candidate["stops"]) ids.push_back(s["id"].get<int>());
  return ids;
}

TEST(ReasonCommand, Figure33ScenarioConfirmsTheTwoDeskRoute) {
  const CommandRun r = run("reason --scenario " + shipped("figure_3_3.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(r.out);
  const auto& c = j["estimation"]["candidates"];
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(stop_ids(c[0]), (std::vector<int>{1, 2}));
  EXPECT_DOUBLE_EQ(c[0]["travel_time_s"].get<double>(), 11.5);
  EXPECT_TRUE(c[1]["through_unknown"].get<bool>());
  EXPECT_EQ(c[1]["steps"], json::parse(R"([{"passage": [1, 2]}])"));
  EXPECT_EQ(c[0]["steps"], json::parse(R"([{"desk": 1}, {"desk": 2}])"));
  EXPECT_EQ(j["estimation"]["reason"]["thesis_section"], "3.3.1");
  EXPECT_EQ(j["prediction"]["reason"]["rule"], "branch-within-window");
  EXPECT_DOUBLE_EQ(c[1]["stay_time_s"].get<double>(), 3.0);
  EXPECT_EQ(j["question"]["about"], "estimation");
  EXPECT_EQ(j["question"]["question"]["text"], "Did you search here?");
  EXPECT_DOUBLE_EQ(j["question"]["question"]["point"][0].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(j["question"]["question"]["point"][1].get<double>(), 2.0);
  EXPECT_EQ(j["answer"]["selection"]["selected"], 0);
}

TEST(ReasonCommand, OpenQuestionAnsweredByPointing) {
  const CommandRun r = run("reason --scenario " + shipped("open_question_pointing.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["question"]["question"]["text"], "Where did you search?");
  EXPECT_DOUBLE_EQ(j["question"]["estimation_reason"]["value"].get<double>(), 1.5);
  const int selected = j["answer"]["selection"]["selected"].get<int>();
  EXPECT_EQ(stop_ids(j["estimation"]["candidates"][selected]), (std::vector<int>{2}));
}

TEST(ReasonCommand, PredictionWhileUnseen) {
  const CommandRun r = run("reason --scenario " + shipped("prediction_unseen.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_TRUE(j["estimation"].is_null());
  EXPECT_DOUBLE_EQ(j["prediction"]["horizon_s"].get<double>(), 13.0);
  ASSERT_EQ(j["prediction"]["candidates"].size(), 2u);
  EXPECT_EQ(stop_ids(j["prediction"]["candidates"][0]), (std::vector<int>{1, 1}));
  EXPECT_EQ(j["prediction"]["candidates"][0]["stops"][1]["kind"], "frontier");
  EXPECT_EQ(j["question"]["question"]["text"], "Where will you search next?");
  EXPECT_EQ(j["answer"]["selection"]["selected"], 1);
}

TEST(ReasonCommand, NeverPolicyAsksNothing) {
  const CommandRun r = run("reason --scenario " + shipped("never_ask.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["estimation"]["candidates"].size(), 2u);
  EXPECT_TRUE(j["question"]["question"].is_null());
  EXPECT_TRUE(j["answer"]["selection"].is_null());
}

TEST(ReasonCommand, NodeBoundIsReported) {
  const CommandRun r = run("reason --scenario " + shipped("open_office_bounded.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["estimation"]["cut"], "node-limit");
  EXPECT_EQ(j["estimation"]["nodes_visited"], 2000);
  EXPECT_FALSE(j["estimation"]["candidates"].empty());
}

TEST(ReasonCommand, BadInputExitsTwoWithoutOutput) {
  const char* tmp_root = std::getenv("COSEEK_TEST_TMP");
  const fs::path dir = fs::path(tmp_root ? tmp_root : "/tmp") / "reason_command";
  fs::create_directories(dir);
  const fs::path bad = dir / "bad.yaml";
  {
    std::ofstream o(bad);
    o << kMinimal << "estimation_typo: 1\n";
  }
  const fs::path out = dir / "out.json";
  fs::remove(out);
  CommandRun r = run("reason --scenario " + bad.string() + " -o " + out.string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find(bad.string() + ":7:1: unknown key 'estimation_typo'"), std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(out));
  r = run("reason --scenario " + (dir / "missing.yaml").string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("cannot open"), std::string::npos) << r.out;
  // A good file with -o writes the same JSON as stdout.
  r = run("reason --scenario " + shipped("figure_3_3.yaml") + " -o " + out.string() + " -q");
  EXPECT_EQ(r.exit_code, 0);
  std::ifstream in(out);
  const std::string written((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(written, run("reason --scenario " + shipped("figure_3_3.yaml")).out);
}

}  // namespace
}  // namespace coseek::reasoning

namespace coseek::reasoning {
namespace {

TEST(ReasonCommand, PersonAsksHaveYouSearchedThere) {
  const CommandRun r = run("reason --scenario " + shipped("person_asks_searched_there.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(r.out);
  const auto& p = j["person_question"];
  EXPECT_EQ(p["answer"], "yes");
  EXPECT_EQ(p["reason"]["rule"], "matched-desk-viewpoint");
  EXPECT_EQ(p["viewpoint"], 1);
  EXPECT_NEAR(p["reason"]["value"].get<double>(), 19.0 * geometry::kPi / 180.0, 1e-9);
  // The robot at (3, -4) faces the person at (0, 0).
  EXPECT_NEAR(p["face_deg"].get<double>(), std::atan2(4.0, -3.0) * 180.0 / geometry::kPi, 1e-9);
}

TEST(ReasonCommand, PersonPointsBetweenTwoSearchedDesks) {
  const CommandRun r = run("reason --scenario " + shipped("person_asks_between_desks.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["person_question"]["answer"], "yes");
  EXPECT_EQ(j["person_question"]["reason"]["rule"], "hit-desk-cluster");
  EXPECT_EQ(j["person_question"]["cluster_desks"], json::parse("[11, 12]"));
}

TEST(Scenario, PersonQuestionVariantsAndErrors) {
  const std::string base = std::string(R"(
observations:
  - {position: [0.0, 0.0], time_s: 0.0}
  - {position: [0.0, 0.0], time_s: 1.0}
robot: {position: [7.7, 0.0], next_viewpoint: [1.0, 1.0]}
)");
  // 7.7 m away: beyond the 7.6 m attention range; with 8 m it points at the next viewpoint.
  auto far = json::parse(reason_about(
      parse_scenario(base + "person_question: {ask: where-will-you-search}\n", "s.yaml")));
  EXPECT_EQ(far["person_question"]["answer"], "no-attention");
  auto near = json::parse(reason_about(parse_scenario(
      base + "person_question: {ask: where-will-you-search, attention_range_m: 8.0}\n", "s.yaml")));
  EXPECT_EQ(near["person_question"]["answer"], "point");
  EXPECT_EQ(near["person_question"]["target"], json::parse("[1.0, 1.0]"));
  try {
    (void)parse_scenario(base + "person_question: {ask: where-did-you-go}\n", "s.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("s.yaml:6:"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace coseek::reasoning
