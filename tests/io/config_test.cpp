// ModelConfig parsing: defaults, round trips, and validation messages that name the field.
#include "model/config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <nlohmann/json.hpp>

#include "core/types.hpp"
#include "io/json_excerpt.hpp"

namespace cwm {
namespace {

using ::testing::HasSubstr;
using nlohmann::json;

bool same(const ModelConfig& a, const ModelConfig& b) { return to_json(a) == to_json(b); }

// parse_config(j) must throw InputError with exactly `message`.
void expect_message(const json& j, const std::string& message) {
  try {
    parse_config(j);
    ADD_FAILURE() << "accepted " << j.dump();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), message) << j.dump();
  }
}

// parse_config(j) must throw InputError mentioning `needle`.
void expect_rejected(const json& j, const std::string& needle) {
  try {
    parse_config(j);
    ADD_FAILURE() << "accepted " << j.dump();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(needle)) << j.dump();
  }
}

TEST(ConfigParse, EmptyObjectGivesDefaults) {
  const ModelConfig c = parse_config(json::object());
  EXPECT_TRUE(same(c, ModelConfig{}));
  EXPECT_EQ(c.latent_dim, 16);
  EXPECT_EQ(c.dt, 0.01);
  EXPECT_TRUE(c.use_boris);
}

TEST(ConfigParse, ToJsonHasEveryFieldWithItsType) {
  const json j = to_json(ModelConfig{});
  EXPECT_EQ(j.size(), 15u);
  for (const char* k : {"latent_dim", "action_dim", "num_charts", "d_model", "n_refine_steps"})
    EXPECT_TRUE(j.at(k).is_number_integer()) << k;
  for (const char* k : {"dt", "gamma_friction", "T_c", "alpha_potential", "beta_curl", "gamma_risk", "jump_beta",
                        "min_length"})
    EXPECT_TRUE(j.at(k).is_number_float()) << k;
  for (const char* k : {"use_boris", "use_jump"}) EXPECT_TRUE(j.at(k).is_boolean()) << k;
}

// REFERENCE-v2.md 5 and REFERENCE.md 8: control_dim marks a 49f8c782 config and is written
// (resolved) for those only; risk_metric_alpha is written only when it is set.
TEST(ConfigParse, ControlDimAndRiskMetricAlpha) {
  const ModelConfig v1 = parse_config(json{{"action_dim", 3}});
  EXPECT_EQ(v1.version, ReferenceVersion::V1);
  EXPECT_EQ(v1.action_width(), 3);
  EXPECT_FALSE(v1.risk_metric());
  const ModelConfig v2 = parse_config(json{{"action_dim", 3}, {"control_dim", 5}, {"risk_metric_alpha", 0.25}});
  EXPECT_EQ(v2.version, ReferenceVersion::V2);
  EXPECT_EQ(v2.action_width(), 5);
  EXPECT_TRUE(v2.risk_metric());
  const json j = to_json(v2);
  EXPECT_EQ(j.at("control_dim"), 5);
  EXPECT_EQ(j.at("risk_metric_alpha"), 0.25);
  EXPECT_TRUE(same(parse_config(j), v2));
  EXPECT_FALSE(to_json(v1).contains("control_dim"));
  EXPECT_FALSE(to_json(v1).contains("risk_metric_alpha"));
  ModelConfig resolved = v1;
  resolved.version = ReferenceVersion::V2;  // a v2 model built without control_dim: C = A, stored resolved
  EXPECT_EQ(to_json(resolved).at("control_dim"), 3);
  expect_message(json{{"control_dim", 0}}, "config: \"control_dim\" must be an integer >= 1 (got 0)");
  expect_message(json{{"risk_metric_alpha", -0.1}}, "config: \"risk_metric_alpha\" must be >= 0 (got -0.1)");
  EXPECT_EQ(parse_reference_version("49f8c782", "x"), ReferenceVersion::V2);
  EXPECT_EQ(parse_reference_version("v1", "x"), ReferenceVersion::V1);
  EXPECT_STREQ(reference_version_name(ReferenceVersion::V1), "ce47b52f");
  EXPECT_THROW(parse_reference_version("49f8c78", "x"), InputError);
}

TEST(ConfigParse, RoundTripsThroughJsonAndText) {
  ModelConfig c;
  c.latent_dim = 3;
  c.action_dim = 2;
  c.num_charts = 5;
  c.d_model = 8;
  c.dt = 0.1 / 3.0;  // not short in decimal: the text must still round-trip exactly
  c.gamma_friction = 2.5;
  c.T_c = 0.0;
  c.alpha_potential = -0.25;
  c.beta_curl = 1e-17;
  c.gamma_risk = 123456.789;
  c.use_boris = false;
  c.use_jump = false;
  c.n_refine_steps = 7;
  c.jump_beta = 3.0;
  c.min_length = 0.0;
  EXPECT_TRUE(same(parse_config(to_json(c)), c));
  const ModelConfig t = parse_config_text(to_json_text(c), "text");
  EXPECT_TRUE(same(t, c));
  EXPECT_EQ(t.dt, c.dt);
  EXPECT_EQ(to_json_text(c).find('\n'), std::string::npos);
}

TEST(ConfigParse, ParsesTheGoldenConfigString) {
  const std::string text =
      R"({"latent_dim": 3, "action_dim": 2, "num_charts": 3, "d_model": 8, "dt": 0.05, "gamma_friction": 1.0,)"
      R"( "T_c": 0.1, "alpha_potential": 0.5, "beta_curl": 0.5, "gamma_risk": 0.01, "use_boris": true,)"
      R"( "use_jump": true, "n_refine_steps": 2, "jump_beta": 1.0, "min_length": 0.03})";
  const ModelConfig c = parse_config_text(text, "golden");
  EXPECT_EQ(c.latent_dim, 3);
  EXPECT_EQ(c.action_dim, 2);
  EXPECT_EQ(c.num_charts, 3);
  EXPECT_EQ(c.d_model, 8);
  EXPECT_EQ(c.dt, 0.05);
  EXPECT_EQ(c.beta_curl, 0.5);
  EXPECT_EQ(c.n_refine_steps, 2);
  EXPECT_EQ(c.min_length, 0.03);
}

TEST(ConfigParse, IntegerLiteralAcceptedForRealField) {
  EXPECT_EQ(parse_config(json{{"gamma_friction", 2}}).gamma_friction, 2.0);
  EXPECT_EQ(parse_config(json{{"T_c", 0}}).T_c, 0.0);
}

TEST(ConfigParse, RejectsUnknownKey) {
  expect_message(json{{"foo", 1}}, "config: unknown key \"foo\"");
  expect_message(json{{"latent_dims", 3}}, "config: unknown key \"latent_dims\"");
}

TEST(ConfigParse, RejectsNonIntegerDimensions) {
  expect_message(json{{"latent_dim", 3.5}}, "config: \"latent_dim\" must be an integer >= 1 (got 3.5)");
  expect_rejected(json{{"latent_dim", 3.0}}, "\"latent_dim\" must be an integer >= 1");
  expect_rejected(json{{"action_dim", "6"}}, "\"action_dim\" must be an integer >= 1");
  expect_rejected(json{{"num_charts", true}}, "\"num_charts\" must be an integer >= 1");
  expect_rejected(json{{"d_model", nullptr}}, "\"d_model\" must be an integer >= 1");
}

// A wrong value is quoted in the message if it is a scalar or a short flat array, and otherwise
// named by its size (io/json_excerpt.hpp): dumping a deeply nested value overflowed the stack
// (tests/fuzz/regressions/model_config/value-nested-100000-deep).
TEST(ConfigParse, QuotesNestedValuesBySize) {
  expect_message(json{{"latent_dim", json::array({1, 2})}}, "config: \"latent_dim\" must be an integer >= 1 (got [1,2])");
  expect_message(json{{"latent_dim", json::array({json::array({1})})}},
                 "config: \"latent_dim\" must be an integer >= 1 (got an array of size 1)");
  expect_message(json{{"dt", json{{"a", 1}, {"b", 2}}}}, "config: \"dt\" must be a number (got an object of size 2)");
  expect_message(json{{"dt", "0.1"}}, "config: \"dt\" must be a number (got \"0.1\")");
}

// A checkpoint's recorded options are quoted in full when shallow, by size when deeply nested.
TEST(ConfigParse, QuotesRecordedOptionsInFullOnlyWhenShallow) {
  EXPECT_EQ(io::json_quote(json{{"lr", 0.001}, {"betas", json::array({0.9, 0.999})}}), "{\"betas\":[0.9,0.999],\"lr\":0.001}");
  json deep = 1;
  for (int i = 0; i < 1000; ++i) deep = json::array({deep});  // the initializer list copies: keep it small
  EXPECT_EQ(io::json_quote(deep), "an array of size 1");
  EXPECT_TRUE(io::json_shallow(json::array({json::array({1})}), 4));
  EXPECT_FALSE(io::json_shallow(json::array({json::array({json::array({1})})}), 2));
}

TEST(ConfigParse, RejectsDimensionsBelowOne) {
  expect_message(json{{"latent_dim", 0}}, "config: \"latent_dim\" must be an integer >= 1 (got 0)");
  expect_rejected(json{{"action_dim", -2}}, "\"action_dim\" must be an integer >= 1 (got -2)");
  expect_rejected(json{{"num_charts", 0}}, "\"num_charts\"");
  expect_rejected(json{{"d_model", 0}}, "\"d_model\"");
  expect_rejected(json{{"n_refine_steps", 0}}, "\"n_refine_steps\" must be an integer >= 1");
}

TEST(ConfigParse, RejectsIntegersBeyondInt) {
  expect_rejected(json{{"latent_dim", int64_t{1} << 40}}, "\"latent_dim\" must be an integer >= 1");
  expect_rejected(json{{"d_model", std::numeric_limits<uint64_t>::max()}}, "\"d_model\" must be an integer >= 1");
  expect_rejected(json{{"n_refine_steps", std::numeric_limits<int64_t>::min()}}, "\"n_refine_steps\"");
}

TEST(ConfigParse, RejectsOutOfRangeReals) {
  expect_message(json{{"dt", -0.01}}, "config: \"dt\" must be > 0 (got -0.01)");
  expect_message(json{{"dt", 0.0}}, "config: \"dt\" must be > 0 (got 0)");
  expect_message(json{{"T_c", -0.5}}, "config: \"T_c\" must be >= 0 (got -0.5)");
  expect_message(json{{"min_length", -1e-3}}, "config: \"min_length\" must be >= 0 (got -0.001)");
}

TEST(ConfigParse, RejectsNonNumbersAndNonFiniteNumbers) {
  expect_message(json{{"dt", "0.1"}}, "config: \"dt\" must be a number (got \"0.1\")");
  expect_rejected(json{{"jump_beta", json::array({1})}}, "\"jump_beta\" must be a number");
  expect_message(json{{"gamma_risk", std::numeric_limits<double>::quiet_NaN()}},
                 "config: \"gamma_risk\" must be finite (got nan)");
  expect_message(json{{"beta_curl", std::numeric_limits<double>::infinity()}},
                 "config: \"beta_curl\" must be finite (got inf)");
}

TEST(ConfigParse, RejectsNonBooleanFlags) {
  expect_message(json{{"use_boris", 1}}, "config: \"use_boris\" must be a boolean (got 1)");
  expect_rejected(json{{"use_jump", "true"}}, "\"use_jump\" must be a boolean");
}

TEST(ConfigParse, RejectsNonObjects) {
  expect_rejected(json::array({1, 2}), "config: must be a JSON object");
  expect_rejected(json(3), "config: must be a JSON object");
}

TEST(ConfigParse, TextErrorsNameTheSource) {
  try {
    parse_config_text("{\"dt\": ", "run.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("run.json: config is not valid JSON"));
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  try {
    parse_config_text(R"({"dt": -0.01})", "run.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "run.json: config: \"dt\" must be > 0 (got -0.01)");
  }
}

}  // namespace
}  // namespace cwm
