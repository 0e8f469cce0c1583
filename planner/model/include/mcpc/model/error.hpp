// Configuration-time errors of the model layer. Messages name the file, line and element.
#pragma once

#include <stdexcept>
#include <string>

namespace mcpc::model {

class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace mcpc::model
