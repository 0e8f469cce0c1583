// The configuration reader: every error names the file, the line and the field path, and says
// what was expected.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "mcpc/model/config.hpp"
#include "mcpc/model/error.hpp"

namespace {

using mcpc::model::ConfigError;
using mcpc::model::ModelError;
using mcpc::model::config::Node;
using ::testing::HasSubstr;

const char* kText = R"(name: demo
weights:
  a: 0.01
  b: 1e-5
count: 3
flag: yes
position: [0.1, 0.2, 0.3]
phases:
  - placements: [left, right]
    duration: {min: 0.5, max: 2}
  - placements: [left]
    duration: {min: 0.5, max: two}
empty:
)";

// The message of the ConfigError `body` throws (and that it is one, and a ModelError).
template <typename F>
std::string error_of(F&& body) {
  try {
    body();
  } catch (const ConfigError& error) {
    const ModelError& base = error;
    return base.what();
  }
  ADD_FAILURE() << "no ConfigError thrown";
  return {};
}

TEST(Config, ReadsScalarsVectorsAndSequences) {
  const Node root = Node::load_text(kText, "demo.yaml");
  EXPECT_EQ(root.require("name").as<std::string>(), "demo");
  EXPECT_DOUBLE_EQ(root.require("weights").require("b").as<double>(), 1e-5);
  EXPECT_EQ(root.require("count").as<int>(), 3);
  EXPECT_TRUE(root.require("flag").as<bool>());
  EXPECT_EQ(root.require("position").as_vector3(), Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(root.require("phases").size(), 2u);
  EXPECT_EQ(root.require("phases")[0].require("placements").as_strings(),
            (std::vector<std::string>{"left", "right"}));
  EXPECT_DOUBLE_EQ(root.get<double>("missing", 4.0), 4.0);
  EXPECT_DOUBLE_EQ(root.require("weights").get<double>("a", 4.0), 0.01);
  EXPECT_FALSE(root.optional("empty").has_value());  // `empty:` is null: absent
  EXPECT_TRUE(root.has("count"));
}

TEST(Config, WhereNamesFileLineAndPath) {
  const Node root = Node::load_text(kText, "demo.yaml");
  EXPECT_EQ(root.where(), "demo.yaml:1");
  EXPECT_EQ(root.require("weights").require("b").where(), "demo.yaml:4: weights.b");
  const Node duration = root.require("phases")[1].require("duration");
  EXPECT_EQ(duration.where(), "demo.yaml:12: phases[1].duration");
  EXPECT_EQ(root.require("phases")[0].require("placements")[1].where(),
            "demo.yaml:9: phases[0].placements[1]");
}

TEST(Config, EntriesKeepFileOrder) {
  const Node root = Node::load_text("z: 1\na: 2\nm: 3\n", "order.yaml");
  std::vector<std::string> keys;
  for (const auto& [key, value] : root.entries()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"z", "a", "m"}));
  EXPECT_EQ(root.entries()[2].second.where(), "order.yaml:3: m");
}

TEST(Config, MissingKeyNamesItAndWhere) {
  const Node root = Node::load_text(kText, "demo.yaml");
  const std::string message =
      error_of([&] { root.require("phases")[0].require("duration").require("initial"); });
  EXPECT_EQ(message, "demo.yaml:10: phases[0].duration: missing key 'initial'");
}

TEST(Config, WrongTypesSayWhatWasFoundAndExpected) {
  const Node root = Node::load_text(kText, "demo.yaml");
  EXPECT_EQ(
      error_of([&] { root.require("phases")[1].require("duration").require("max").as<double>(); }),
      "demo.yaml:12: phases[1].duration.max: expected a number, got 'two'");
  EXPECT_THAT(error_of([&] { root.require("name").as<int>(); }),
              HasSubstr("demo.yaml:1: name: expected an integer, got 'demo'"));
  EXPECT_THAT(error_of([&] { root.require("weights").require("a").as<int>(); }),
              HasSubstr("expected an integer, got '0.01'"));
  EXPECT_THAT(error_of([&] { root.require("name").as<bool>(); }),
              HasSubstr("name: expected true or false, got 'demo'"));
  EXPECT_THAT(error_of([&] { root.require("weights").as<std::string>(); }),
              HasSubstr("demo.yaml:3: weights: expected a string, got a map"));
  EXPECT_THAT(error_of([&] { root.require("weights").as<double>(); }),
              HasSubstr("expected a number, got a map"));
  EXPECT_THAT(error_of([&] { root.require("name").require("x"); }),
              HasSubstr("name: expected a map with the key 'x', got 'demo'"));
  EXPECT_THAT(error_of([&] { root.require("name").size(); }),
              HasSubstr("name: expected a list, got 'demo'"));
  EXPECT_THAT(error_of([&] { root.require("name").entries(); }),
              HasSubstr("name: expected a map, got 'demo'"));
}

TEST(Config, NonFiniteNumbersAreRefused) {
  const Node root = Node::load_text("x: .inf\ny: .nan\n", "inf.yaml");
  EXPECT_THAT(error_of([&] { root.require("x").as<double>(); }),
              HasSubstr("inf.yaml:1: x: expected a finite number"));
  EXPECT_THAT(error_of([&] { root.require("y").as<double>(); }),
              HasSubstr("inf.yaml:2: y: expected a finite number"));
}

TEST(Config, VectorSizesAreChecked) {
  const Node root = Node::load_text("kappa: [1, 1, 0]\np: [1, 2]\nq: 3\n", "v.yaml");
  EXPECT_EQ(root.require("kappa").as_doubles(3).size(), 3u);
  EXPECT_EQ(error_of([&] { root.require("kappa").as_doubles(6); }),
            "v.yaml:1: kappa: expected a list of 6 numbers, got a list of 3");
  EXPECT_THAT(error_of([&] { root.require("p").as_vector3(); }),
              HasSubstr("v.yaml:2: p: expected a list of 3 numbers, got a list of 2"));
  EXPECT_THAT(error_of([&] { root.require("q").as_vector3(); }),
              HasSubstr("v.yaml:3: q: expected a list of 3 numbers, got '3'"));
  EXPECT_THAT(error_of([&] { root.require("kappa")[3]; }),
              HasSubstr("kappa: expected at least 4 entries, got a list of 3"));
}

TEST(Config, UnknownKeysAreNamedWithTheAllowedOnes) {
  const Node root = Node::load_text("name: x\ndurration: 1\n", "typo.yaml");
  EXPECT_NO_THROW(root.expect_keys({"name", "durration"}));
  EXPECT_EQ(error_of([&] {
              root.expect_keys({"name", "duration"});
            }),
            "typo.yaml:2: unknown key 'durration' (expected one of: name, duration)");
  const Node nested = Node::load_text("a:\n  b: 1\n  c: 2\n", "nested.yaml");
  EXPECT_EQ(error_of([&] { nested.require("a").expect_keys({"b"}); }),
            "nested.yaml:3: a: unknown key 'c' (expected one of: b)");
}

TEST(Config, DuplicateKeysAreRefused) {
  const Node root = Node::load_text("a: 1\nb: 2\na: 3\n", "dup.yaml");
  EXPECT_EQ(error_of([&] {
              root.expect_keys({"a", "b"});
            }),
            "dup.yaml:3: the key 'a' is given twice");
}

TEST(Config, FailNamesWhere) {
  const Node root = Node::load_text(kText, "demo.yaml");
  EXPECT_EQ(error_of([&] { root.require("count").fail("must be even, got 3"); }),
            "demo.yaml:5: count: must be even, got 3");
}

TEST(Config, MalformedYamlGivesTheParsersLine) {
  EXPECT_THAT(error_of([] { Node::load_text("a: 1\nb: [1, 2\nc: 3\n", "bad.yaml"); }),
              HasSubstr("bad.yaml:"));
  const std::string message = error_of([] { Node::load_text("a: 1\n  b: 2\n", "bad.yaml"); });
  EXPECT_THAT(message, HasSubstr("bad.yaml:2: not valid YAML"));
}

TEST(Config, FilesMissingUnreadableOrNotYaml) {
  EXPECT_EQ(error_of([] { Node::load_file("/nonexistent/scenario.yaml"); }),
            "/nonexistent/scenario.yaml: no such file");
  const auto dir = std::filesystem::temp_directory_path() / "mcpc_test_config";
  std::filesystem::create_directories(dir);
  EXPECT_THAT(error_of([&] { Node::load_file(dir.string()); }), HasSubstr("is a directory"));
  const auto bad = dir / "bad.yaml";
  std::ofstream(bad) << "a: 1\nb: {c: 2\n";
  EXPECT_THAT(error_of([&] { Node::load_file(bad.string()); }),
              HasSubstr(bad.string() + ":3: not valid YAML"));
  const auto good = dir / "good.yaml";
  std::ofstream(good) << "a: 1\nb: 2\n";
  const Node root = Node::load_file(good.string());
  EXPECT_EQ(root.require("b").where(), good.string() + ":2: b");
  std::filesystem::remove_all(dir);
}

}  // namespace
