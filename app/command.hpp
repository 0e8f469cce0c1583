// The `mcpc` program's subcommands. Each app/cmd_*.cpp file registers one with
// MCPC_REGISTER_COMMAND; main.cpp dispatches on the first argument and prints `mcpc --help`.
#pragma once

#include <string_view>
#include <vector>

namespace mcpc::app {

struct Command {
  std::string_view name;     // first argument, e.g. "model"
  std::string_view summary;  // one line for `mcpc --help`
  std::string_view usage;    // full usage text for `mcpc NAME --help`
  // Runs the command on the arguments after its name; returns the process exit code.
  int (*run)(int argc, char** argv);
};

// Registered commands, sorted by name.
const std::vector<Command>& commands();

struct CommandRegistrar {
  explicit CommandRegistrar(const Command& command);
};

// True when argv holds --help or -h.
bool wants_help(int argc, char** argv);

}  // namespace mcpc::app

#define MCPC_REGISTER_COMMAND(identifier, ...)                           \
  static const ::mcpc::app::CommandRegistrar mcpc_command_##identifier { \
    ::mcpc::app::Command {                                               \
      __VA_ARGS__                                                        \
    }                                                                    \
  }
