// `mcpc report DIR [-o FILE] [--robot YAML]`: writes a self-contained report.html (the viewer page
// with its data, scripts and the directory's PNG plots inlined) that opens from disk.
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <string>

#include "command.hpp"
#include "mcpc/viewer/page.hpp"

namespace mcpc::app {
namespace {

struct ReportArguments {
  std::string input;
  std::string output;
  std::string robot;
};

int report(const ReportArguments& o) {
  viewer::ViewOptions options;
  options.robot = o.robot;
  try {
    const auto written = viewer::write_report(o.input, o.output, options);
    std::cout << "mcpc report: wrote " << written.string() << " (open it in a browser)\n";
  } catch (const viewer::ViewerError& error) {
    std::cerr << "mcpc report: " << error.what() << "\n";
    return 1;
  }
  return 0;
}

Action setup_report(CLI::App& cli) {
  auto o = std::make_shared<ReportArguments>();
  cli.description(
      "Writes the viewer page of DIR (an output directory of `mcpc plan`, `mcpc run` or\n"
      "`mcpc replay`; or any FILE `mcpc view` reads) as one self-contained HTML file, with its\n"
      "data, scripts and DIR's PNG plots inlined, that opens from disk without a server. Bad\n"
      "input: the report shows the error and the command exits with status 1.");
  cli.add_option("DIR", o->input, "what to report")->required();
  cli.add_option("-o,--output", o->output,
                 "the HTML file (default: DIR/report.html; for a FILE, ./report.html)");
  cli.add_option("--robot", o->robot,
                 "robot YAML or URDF (default: the plan's, else config/robots/hrp2/hrp2.yaml)");
  return [o] { return report(*o); };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(report, "report",
                          "write a self-contained report.html of a plan, run or replay",
                          setup_report);

}  // namespace mcpc::app
