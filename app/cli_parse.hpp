// How every mcpc program reads its command line with CLI11: the `mcpc` subcommands (main.cpp)
// and the benchmark programs that `mcpc bench` runs (tests/bench/bench_support.cpp). One place
// decides what a bad value prints, so that every program names the option and what it expects.
// Header-only: the benchmark programs are built without the app.
#pragma once

#include <CLI/CLI.hpp>

#include <algorithm>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

namespace mcpc::cli {

// Checks of a number option's text, in place of CLI11's PositiveNumber and NonNegativeNumber,
// whose message for text that is no number is a range up to the largest double. Named like
// them, so the help says FLOAT:POSITIVE, INT:NONNEGATIVE, ...
inline CLI::Validator number_check(bool (*accept)(double), const char* name, const char* must_be) {
  return CLI::Validator(
      [accept, must_be](std::string& text) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(text, value)) return "'" + text + "' is not a number";
        return accept(value) ? std::string() : "'" + text + "' is not " + must_be;
      },
      name);
}
inline const CLI::Validator positive =
    number_check([](double value) { return value > 0.0; }, "POSITIVE", "positive");
inline const CLI::Validator non_negative =
    number_check([](double value) { return value >= 0.0; }, "NONNEGATIVE", "zero or more");

// " (expected TYPE)" when `message` is about the value of an option of `cli` or one of its
// subcommands (CLI11 names the option; its type name says what it takes, e.g. INT,
// FLOAT:POSITIVE, TEXT:{mock,hrp2-sim}); empty otherwise.
inline std::string expected_value(const CLI::App& cli, const std::string& message) {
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

// Parses `arguments` (in order, without the program's name) into `cli`. Returns nothing when the
// program goes on; otherwise the exit status it ends with, having printed: 0 after --help (the
// help CLI11 generates from the definitions, on standard output), 2 after a parse error
// ("PROGRAM: MESSAGE (expected TYPE)" and where to find the help, on standard error).
inline std::optional<int> parse(CLI::App& cli, std::vector<std::string> arguments,
                                const std::string& program) {
  std::reverse(arguments.begin(), arguments.end());  // CLI11 takes them last first
  try {
    cli.parse(arguments);
  } catch (const CLI::CallForHelp& help) {
    return cli.exit(help);
  } catch (const CLI::ParseError& error) {
    std::cerr << program << ": " << error.what() << expected_value(cli, error.what()) << "\nRun "
              << program << " --help for more information.\n";
    return 2;
  }
  return std::nullopt;
}

}  // namespace mcpc::cli
