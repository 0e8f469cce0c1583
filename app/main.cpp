// mcpc: multi-contact preview controller. One program, one subcommand per job (command.hpp).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "command.hpp"

namespace mcpc::app {
namespace {

std::vector<Command>& registry() {
  static std::vector<Command> all;
  return all;
}

void print_help(std::ostream& out) {
  out << "mcpc — multi-contact preview controller for humanoid robots\n\n"
         "usage: mcpc COMMAND [ARGS...]\n       mcpc COMMAND --help\n\ncommands:\n";
  for (const Command& command : commands()) {
    out << "  " << command.name
        << std::string(10 - std::min<std::size_t>(9, command.name.size()), ' ') << command.summary
        << "\n";
  }
}

// " (expected TYPE)" when `message` is about the value of an option of `cli` or one of its
// subcommands (CLI11 names the option; its type name says what it takes, e.g. INT,
// FLOAT:POSITIVE, TEXT:{mock,hrp2-sim}); empty otherwise.
std::string expected_value(const CLI::App& cli, const std::string& message) {
  for (const CLI::Option* option : cli.get_options()) {
    for (const std::string& name : option->get_lnames()) {
      if (message.find("--" + name + " ") != std::string::npos ||
          message.find("--" + name + ":") != std::string::npos) {
        return option->get_type_name().empty() ? "" : " (expected " + option->get_type_name() + ")";
      }
    }
  }
  for (const CLI::App* sub : cli.get_subcommands({})) {
    const std::string found = expected_value(*sub, message);
    if (!found.empty()) return found;
  }
  return "";
}

// Parses the arguments after the command's name with its CLI11 definitions and runs its action.
int run_cli_command(const Command& command, int argc, char** argv) {
  CLI::App cli(std::string(command.summary), "mcpc " + std::string(command.name));
  const Action action = command.setup(cli);
  std::vector<std::string> arguments(argv, argv + argc);
  std::reverse(arguments.begin(), arguments.end());  // CLI11 takes them last first
  try {
    cli.parse(arguments);
  } catch (const CLI::CallForHelp& help) {
    return cli.exit(help);
  } catch (const CLI::ParseError& error) {
    std::cerr << "mcpc " << command.name << ": " << error.what()
              << expected_value(cli, error.what()) << "\nRun mcpc " << command.name
              << " --help for more information.\n";
    return 2;
  }
  return action();
}

}  // namespace

const std::vector<Command>& commands() {
  return registry();
}

bool wants_help(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--help" || arg == "-h") return true;
  }
  return false;
}

CommandRegistrar::CommandRegistrar(const Command& command) {
  auto& all = registry();
  all.push_back(command);
  std::sort(all.begin(), all.end(),
            [](const Command& a, const Command& b) { return a.name < b.name; });
}

}  // namespace mcpc::app

int main(int argc, char** argv) {
  using mcpc::app::commands;
  if (argc < 2 || std::string_view(argv[1]) == "--help" || std::string_view(argv[1]) == "-h" ||
      std::string_view(argv[1]) == "help") {
    mcpc::app::print_help(argc < 2 ? std::cerr : std::cout);
    return argc < 2 ? 2 : 0;
  }
  const std::string_view name = argv[1];
  for (const auto& command : commands()) {
    if (command.name != name) continue;
    try {
      if (command.setup != nullptr) return mcpc::app::run_cli_command(command, argc - 2, argv + 2);
      if (mcpc::app::wants_help(argc - 2, argv + 2)) {
        std::cout << command.usage;
        return 0;
      }
      return command.run(argc - 2, argv + 2);
    } catch (const std::exception& error) {
      std::cerr << "mcpc " << name << ": error: " << error.what() << "\n";
      return 1;
    }
  }
  std::cerr << "mcpc: unknown command '" << name << "' (see mcpc --help)\n";
  return 2;
}
