// The one configuration reader: a view of a YAML node that knows its file and its field path, so
// every message it gives reads `file:line: field.path: what was wrong, what was expected`.
//
//   const auto root = config::Node::load_file("config/scenarios/walk.yaml");
//   root.expect_keys({"name", "robot", "phases"});       // a typo is an error, not ignored
//   const auto robot = root.require("robot").as<std::string>();
//   const double a = root.get<double>("torque_weight", 1e-2);
//   for (const auto& [key, node] : root.require("initial").entries()) { … }  // file order
//   const auto phase = root.require("phases")[3];       // where(): walk.yaml:40: phases[3]
//
// Configuration time only: it allocates, copies strings and throws model::ConfigError.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cstddef>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mcpc::model::config {

class Node {
 public:
  // Reads and parses a file. Throws ConfigError when it is missing, unreadable or not YAML (with
  // the parser's line).
  static Node load_file(const std::string& path);
  // Parses text already read; `file` names it in messages.
  static Node load_text(const std::string& text, const std::string& file);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }  // e.g. phases[3].placements[1]; "" at the root
  int line() const { return line_; }                 // 1-based; 0 when unknown
  // `file:line: path` (without the path at the root).
  std::string where() const;

  bool is_map() const { return node_.IsMap(); }
  bool is_sequence() const { return node_.IsSequence(); }
  bool is_scalar() const { return node_.IsScalar(); }
  bool is_null() const { return !node_.IsDefined() || node_.IsNull(); }

  // The child `key` of a map; throws naming the missing key and where it was expected.
  Node require(const std::string& key) const;
  // The child `key` of a map, or nothing when it is absent or null (`key:` with no value).
  std::optional<Node> optional(const std::string& key) const;
  // The child `key` as T, or `fallback` when it is absent or null.
  template <typename T>
  T get(const std::string& key, const T& fallback) const {
    const auto child = optional(key);
    return child ? child->as<T>() : fallback;
  }
  bool has(const std::string& key) const { return optional(key).has_value(); }

  // The scalar as double (finite), int, bool or std::string; a wrong type is an error naming
  // what was found and what was expected.
  template <typename T>
  T as() const;
  Eigen::Vector3d as_vector3() const;
  // A list of finite numbers; of exactly `expected_size` entries unless it is negative.
  std::vector<double> as_doubles(int expected_size = -1) const;
  // A list of strings.
  std::vector<std::string> as_strings() const;

  // Sequences: the number of entries and entry `index` (path `…[index]`).
  std::size_t size() const;
  Node operator[](std::size_t index) const;
  // The entries of a sequence (an error if this is not one; an empty list when null).
  std::vector<Node> items() const;
  // The entries of a map in file order (an error if this is not one; none when null), each
  // value with the path `….key`.
  std::vector<std::pair<std::string, Node>> entries() const;

  // Errors on a key not in `allowed` (naming it and listing the allowed ones) and on a key given
  // twice. Also an error if this is not a map (a null node passes: it has no keys).
  void expect_keys(std::initializer_list<std::string_view> allowed) const;

  // Throws ConfigError: `where(): what`.
  [[noreturn]] void fail(const std::string& what) const;

  // The underlying yaml-cpp node, for what this view does not cover.
  const YAML::Node& yaml() const { return node_; }

 private:
  Node(YAML::Node node, std::string file, std::string path, int line);
  Node child(const YAML::Node& node, std::string path) const;
  void expect_map(const std::string& what) const;
  std::string describe() const;  // what this node is, for messages: a map, a list, 'text', …

  YAML::Node node_;
  std::string file_;
  std::string path_;
  int line_ = 0;
};

template <>
double Node::as<double>() const;
template <>
int Node::as<int>() const;
template <>
bool Node::as<bool>() const;
template <>
std::string Node::as<std::string>() const;

}  // namespace mcpc::model::config
