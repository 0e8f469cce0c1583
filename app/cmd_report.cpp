// `mcpc report DIR [-o FILE] [--robot YAML]`: writes a self-contained report.html (the viewer page
// with its data, scripts and the directory's PNG plots inlined) that opens from disk.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "command.hpp"
#include "mcpc/viewer/page.hpp"

namespace mcpc::app {
namespace {

struct ReportArguments {
  std::string input;
  std::string output;
  std::string robot;
};

void define_options(CLI::App& app, ReportArguments& args) {
  app.description(
      "Writes the viewer page of DIR (an output directory of `mcpc plan`, `mcpc run` or\n"
      "`mcpc replay`; or any FILE `mcpc view` reads) as one self-contained HTML file, with its\n"
      "data, scripts and DIR's PNG plots inlined, that opens from disk without a server. Bad\n"
      "input: the report shows the error and the command exits with status 1.");
  app.add_option("DIR", args.input, "what to report")->required();
  app.add_option("-o,--output", args.output,
                 "the HTML file (default: DIR/report.html; for a FILE, ./report.html)");
  app.add_option("--robot", args.robot,
                 "robot YAML or URDF (default: the plan's, else config/robots/hrp2/hrp2.yaml)");
}

std::string usage() {
  CLI::App app("", "mcpc report");
  ReportArguments args;
  define_options(app, args);
  return app.help();
}

int run_report(int argc, char** argv) {
  CLI::App app("", "mcpc report");
  ReportArguments args;
  define_options(app, args);
  std::vector<std::string> arguments(argv, argv + argc);
  std::reverse(arguments.begin(), arguments.end());  // CLI11 takes them last first
  try {
    app.parse(arguments);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }
  viewer::ViewOptions options;
  options.robot = args.robot;
  try {
    const auto written = viewer::write_report(args.input, args.output, options);
    std::cout << "mcpc report: wrote " << written.string() << " (open it in a browser)\n";
  } catch (const viewer::ViewerError& error) {
    std::cerr << "mcpc report: " << error.what() << "\n";
    return 1;
  }
  return 0;
}

const std::string usage_text = usage();

}  // namespace

MCPC_REGISTER_COMMAND(report, "report",
                      "write a self-contained report.html of a plan, run or replay", usage_text,
                      run_report);

}  // namespace mcpc::app
