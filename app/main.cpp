// mcpc: multi-contact preview controller. One program, one subcommand per job (command.hpp).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <exception>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "cli_parse.hpp"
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

// Parses the arguments after the command's name with its CLI11 definitions and runs its action.
int run_cli_command(const Command& command, int argc, char** argv) {
  CLI::App cli(std::string(command.summary), "mcpc " + std::string(command.name));
  const Action action = command.setup(cli);
  const std::vector<std::string> arguments(argv, argv + argc);
  if (const std::optional<int> done =
          mcpc::cli::parse(cli, arguments, "mcpc " + std::string(command.name)))
    return *done;
  return action();
}

}  // namespace

const std::vector<Command>& commands() {
  return registry();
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
      return mcpc::app::run_cli_command(command, argc - 2, argv + 2);
    } catch (const std::exception& error) {
      std::cerr << "mcpc " << name << ": error: " << error.what() << "\n";
      return 1;
    }
  }
  std::cerr << "mcpc: unknown command '" << name << "' (see mcpc --help)\n";
  return 2;
}
