// The `mcpc` program's subcommands. One command-line parser (CLI11) serves all of them, so a bad
// value names its option and what was expected, and `mcpc NAME --help` is generated from the
// same definitions that parse.
//
// A command is one app/cmd_NAME.cpp file that defines its options and its action in one place
// and registers them:
//
//   Action setup_sample(CLI::App& cli) {
//     auto o = std::make_shared<SampleOptions>();           // lives as long as the action
//     cli.add_option("PLAN", o->plan, "plan.json")->required();
//     cli.add_option("--rate", o->rate_hz, "samples per second")->check(mcpc::cli::positive);
//     return [o] { return sample(*o); };                    // runs after a successful parse
//   }
//   MCPC_REGISTER_CLI_COMMAND(sample, "sample", "sample a plan as CSV", setup_sample);
//
// main.cpp gives `setup` a CLI::App named "mcpc NAME" described by the summary, parses the
// arguments after NAME into it, prints CLI11's help or error (exit status 0 or 2) and otherwise
// runs the action; an exception from the action is printed as "mcpc NAME: error: ..." (exit 1).
// Nested subcommands (`mcpc model inspect`) are cli.add_subcommand() inside setup.
#pragma once

#include <functional>
#include <string_view>
#include <vector>

namespace CLI {
class App;
}

namespace mcpc::app {

// What a command does once its arguments are parsed; returns the process exit code.
using Action = std::function<int()>;

struct Command {
  std::string_view name;     // first argument, e.g. "model"
  std::string_view summary;  // one line for `mcpc --help`
  // Defines the options on `cli` and returns the action.
  Action (*setup)(CLI::App& cli) = nullptr;
};

// Registered commands, sorted by name.
const std::vector<Command>& commands();

struct CommandRegistrar {
  explicit CommandRegistrar(const Command& command);
};

}  // namespace mcpc::app

#define MCPC_REGISTER_CLI_COMMAND(identifier, name, summary, setup)      \
  static const ::mcpc::app::CommandRegistrar mcpc_command_##identifier { \
    ::mcpc::app::Command {                                               \
      name, summary, setup                                               \
    }                                                                    \
  }
