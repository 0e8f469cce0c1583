// Configuration-time errors of the model layer. Messages name the file, line and element.
#pragma once

#include <stdexcept>
#include <string>

namespace mcpc::model {

class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An error in a configuration file (robot YAML, scenario, CAN map, …), thrown by config::Node:
// `file:line: field.path: what was wrong, what was expected`.
class ConfigError : public ModelError {
 public:
  using ModelError::ModelError;
};

}  // namespace mcpc::model
