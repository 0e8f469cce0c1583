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
//     cli.add_option("--rate", o->rate_hz, "samples per second")->check(CLI::PositiveNumber);
//     return [o] { return sample(*o); };                    // runs after a successful parse
//   }
//   MCPC_REGISTER_CLI_COMMAND(sample, "sample", "sample a plan as CSV", setup_sample);
//
// main.cpp gives `setup` a CLI::App named "mcpc NAME" described by the summary, parses the
// arguments after NAME into it, prints CLI11's help or error (exit status 0 or 2) and otherwise
// runs the action; an exception from the action is printed as "mcpc NAME: error: ..." (exit 1).
// Nested subcommands (`mcpc model inspect`) are cli.add_subcommand() inside setup.
//
// A command written as a plain `int run(int argc, char** argv)` that parses with CLI11 itself
// plugs in with MCPC_REGISTER_COMMAND(identifier, name, summary, usage, run): argv holds the
// arguments after NAME (argv[0] is the first of them, not a program name) and `usage` is what
// `mcpc NAME --help` prints (e.g. the CLI::App's help()). Converting such a command means moving
// its option definitions into a setup function as above.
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
  // Self-parsing commands: the full usage text for `mcpc NAME --help`, and the command itself.
  std::string_view usage;
  int (*run)(int argc, char** argv) = nullptr;
  // CLI11 commands: defines the options on `cli` and returns the action.
  Action (*setup)(CLI::App& cli) = nullptr;
};

// Registered commands, sorted by name.
const std::vector<Command>& commands();

struct CommandRegistrar {
  explicit CommandRegistrar(const Command& command);
};

// True when argv holds --help or -h (for self-parsing commands).
bool wants_help(int argc, char** argv);

}  // namespace mcpc::app

#define MCPC_REGISTER_CLI_COMMAND(identifier, name, summary, setup)      \
  static const ::mcpc::app::CommandRegistrar mcpc_command_##identifier { \
    ::mcpc::app::Command {                                               \
      name, summary, {}, nullptr, setup                                  \
    }                                                                    \
  }

#define MCPC_REGISTER_COMMAND(identifier, ...)                           \
  static const ::mcpc::app::CommandRegistrar mcpc_command_##identifier { \
    ::mcpc::app::Command {                                               \
      __VA_ARGS__                                                        \
    }                                                                    \
  }
