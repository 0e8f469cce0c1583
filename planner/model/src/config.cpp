#include "mcpc/model/config.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "mcpc/model/error.hpp"

namespace mcpc::model::config {
namespace {

int line_of(const YAML::Node& node, int fallback) {
  if (!node.IsDefined()) return fallback;
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : fallback;
}

std::string join(std::initializer_list<std::string_view> names) {
  std::string list;
  for (const auto name : names) {
    if (!list.empty()) list += ", ";
    list += name;
  }
  return list;
}

}  // namespace

Node::Node(YAML::Node node, std::string file, std::string path, int line)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)), line_(line) {}

Node Node::load_file(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) throw ConfigError(path + ": no such file");
  if (std::filesystem::is_directory(path, error)) {
    throw ConfigError(path + ": is a directory, expected a YAML file");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  if (!in || !(text << in.rdbuf())) {
    // An empty file reads nothing and sets failbit too: treat it as empty text.
    if (!in.is_open()) throw ConfigError(path + ": cannot read the file");
  }
  return load_text(text.str(), path);
}

Node Node::load_text(const std::string& text, const std::string& file) {
  try {
    YAML::Node root = YAML::Load(text);
    return Node(root, file, "", line_of(root, 1));
  } catch (const YAML::Exception& error) {
    throw ConfigError(file + ":" + std::to_string(error.mark.line + 1) +
                      ": not valid YAML: " + error.msg);
  }
}

std::string Node::where() const {
  std::string text = file_;
  if (line_ > 0) text += ":" + std::to_string(line_);
  if (!path_.empty()) text += ": " + path_;
  return text;
}

void Node::fail(const std::string& what) const {
  throw ConfigError(where() + ": " + what);
}

Node Node::child(const YAML::Node& node, std::string path) const {
  return Node(node, file_, std::move(path), line_of(node, line_));
}

std::string Node::describe() const {
  if (!node_.IsDefined() || node_.IsNull()) return "nothing";
  if (node_.IsMap()) return "a map";
  if (node_.IsSequence()) return "a list of " + std::to_string(node_.size());
  return "'" + node_.Scalar() + "'";
}

void Node::expect_map(const std::string& what) const {
  if (!node_.IsMap()) fail("expected a map" + what + ", got " + describe());
}

Node Node::require(const std::string& key) const {
  expect_map(" with the key '" + key + "'");
  const YAML::Node value = node_[key];
  if (!value.IsDefined()) fail("missing key '" + key + "'");
  return child(value, path_.empty() ? key : path_ + "." + key);
}

std::optional<Node> Node::optional(const std::string& key) const {
  if (is_null()) return std::nullopt;
  expect_map("");
  const YAML::Node value = node_[key];
  if (!value.IsDefined() || value.IsNull()) return std::nullopt;
  return child(value, path_.empty() ? key : path_ + "." + key);
}

template <>
double Node::as<double>() const {
  if (!node_.IsScalar()) fail("expected a number, got " + describe());
  double value = 0.0;
  try {
    value = node_.as<double>();
  } catch (const YAML::Exception&) {
    fail("expected a number, got " + describe());
  }
  if (!std::isfinite(value)) fail("expected a finite number, got " + describe());
  return value;
}

template <>
int Node::as<int>() const {
  if (!node_.IsScalar()) fail("expected an integer, got " + describe());
  try {
    return node_.as<int>();
  } catch (const YAML::Exception&) {
    fail("expected an integer, got " + describe());
  }
}

template <>
bool Node::as<bool>() const {
  if (!node_.IsScalar()) fail("expected true or false, got " + describe());
  try {
    return node_.as<bool>();
  } catch (const YAML::Exception&) {
    fail("expected true or false, got " + describe());
  }
}

template <>
std::string Node::as<std::string>() const {
  if (!node_.IsScalar()) fail("expected a string, got " + describe());
  return node_.Scalar();
}

std::vector<double> Node::as_doubles(int expected_size) const {
  const std::string count = expected_size >= 0
                                ? "a list of " + std::to_string(expected_size) + " numbers"
                                : "a list of numbers";
  if (!node_.IsSequence()) fail("expected " + count + ", got " + describe());
  if (expected_size >= 0 && node_.size() != static_cast<std::size_t>(expected_size)) {
    fail("expected " + count + ", got " + describe());
  }
  std::vector<double> values;
  values.reserve(node_.size());
  for (std::size_t i = 0; i < node_.size(); ++i) values.push_back((*this)[i].as<double>());
  return values;
}

Eigen::Vector3d Node::as_vector3() const {
  const std::vector<double> values = as_doubles(3);
  return {values[0], values[1], values[2]};
}

std::vector<std::string> Node::as_strings() const {
  std::vector<std::string> values;
  for (const Node& item : items()) values.push_back(item.as<std::string>());
  return values;
}

std::size_t Node::size() const {
  if (is_null()) return 0;
  if (!node_.IsSequence()) fail("expected a list, got " + describe());
  return node_.size();
}

Node Node::operator[](std::size_t index) const {
  if (!node_.IsSequence()) fail("expected a list, got " + describe());
  if (index >= node_.size()) {
    fail("expected at least " + std::to_string(index + 1) + " entries, got " + describe());
  }
  return child(node_[index], path_ + "[" + std::to_string(index) + "]");
}

std::vector<Node> Node::items() const {
  std::vector<Node> result;
  const std::size_t count = size();
  result.reserve(count);
  for (std::size_t i = 0; i < count; ++i) result.push_back((*this)[i]);
  return result;
}

std::vector<std::pair<std::string, Node>> Node::entries() const {
  std::vector<std::pair<std::string, Node>> result;
  if (is_null()) return result;
  expect_map("");
  for (const auto& entry : node_) {
    const Node key = child(entry.first, path_);
    const std::string name = key.as<std::string>();
    Node value = child(entry.second, path_.empty() ? name : path_ + "." + name);
    if (!entry.second.IsDefined() || entry.second.IsNull()) value.line_ = key.line_;
    result.emplace_back(name, std::move(value));
  }
  return result;
}

void Node::expect_keys(std::initializer_list<std::string_view> allowed) const {
  if (is_null()) return;
  expect_map("");
  std::set<std::string> seen;
  for (const auto& entry : node_) {
    const Node key = child(entry.first, path_);
    const std::string name = key.as<std::string>();
    bool known = false;
    for (const auto candidate : allowed) known = known || candidate == name;
    if (!known) {
      key.fail("unknown key '" + name + "' (expected one of: " + join(allowed) + ")");
    }
    if (!seen.insert(name).second) key.fail("the key '" + name + "' is given twice");
  }
}

}  // namespace mcpc::model::config
