// `mcpc view FILE [--port N] [--robot YAML]`: serves the viewer page of a plan, a sampled CSV, a
// motion, or a run or replay directory on 127.0.0.1 and prints the address to open.
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>

#include "command.hpp"
#include "mcpc/viewer/http_server.hpp"
#include "mcpc/viewer/page.hpp"

namespace mcpc::app {
namespace {

struct ViewArguments {
  std::string input;
  int port = 8000;
  std::string robot;
};

std::atomic<bool> stop_requested{false};

void on_signal(int) {
  stop_requested = true;
}

std::string content_type(const std::string& name) {
  if (name.ends_with(".js")) return "text/javascript; charset=utf-8";
  if (name.ends_with(".css")) return "text/css; charset=utf-8";
  return "application/octet-stream";
}

int view(const ViewArguments& args) {
  viewer::ViewOptions options;
  options.robot = args.robot;
  nlohmann::json data;
  try {
    data = viewer::load_view_data(args.input, options);
  } catch (const viewer::ViewerError& error) {
    std::cerr << "mcpc view: " << error.what() << "\n";
    return 1;
  }
  const std::string page = viewer::render_page(data, viewer::PageMode::served);
  const std::string data_text = data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  for (const auto& warning : data["warnings"])
    std::cerr << "mcpc view: note: " << warning.get<std::string>() << "\n";

  std::unique_ptr<viewer::HttpServer> server_owner;
  try {
    server_owner = std::make_unique<viewer::HttpServer>(args.port);
  } catch (const std::runtime_error& error) {
    std::cerr << "mcpc view: " << error.what() << " (--port 0 takes any free port)\n";
    return 1;
  }
  viewer::HttpServer& server = *server_owner;
  struct sigaction action {};
  action.sa_handler = on_signal;  // no SA_RESTART: poll() returns and the loop sees the flag
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::cout << "mcpc view: " << args.input << " at " << server.address()
            << "  (open it in a browser; Ctrl-C stops)" << std::endl;
  server.serve(
      [&](const std::string& path) -> viewer::HttpResponse {
        if (path == "/" || path == "/index.html") return {200, "text/html; charset=utf-8", page};
        if (path == "/data.json") return {200, "application/json", data_text};
        if (path.starts_with("/static/")) {
          const std::string name = path.substr(8);
          if (auto file = viewer::static_file(name)) return {200, content_type(name), *file};
        }
        return {404, "text/plain", "not found: " + path + "\n"};
      },
      stop_requested);
  std::cout << "mcpc view: stopped" << std::endl;
  return 0;
}

Action setup_view(CLI::App& cli) {
  auto o = std::make_shared<ViewArguments>();
  cli.description(
      "Serves, on 127.0.0.1 only, a page that plays the motion of FILE: the robot from its URDF,\n"
      "the scenario's obstacles, contact points and forces with their friction cones, the centre\n"
      "of mass, and charts of joint torques against their limits, contact forces, collision\n"
      "distances and planned against measured joint angles, linked to the time line.\n"
      "FILE: a plan.json, a sampled CSV (`mcpc sample`), a motion CSV (config/motions/), or an\n"
      "output directory of `mcpc plan`, `mcpc run` or `mcpc replay`. Ctrl-C stops the server.");
  cli.add_option("FILE", o->input, "what to show")->required();
  cli.add_option("--port", o->port, "port to listen on (0: any free port)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  cli.add_option("--robot", o->robot,
                 "robot YAML or URDF (default: the plan's, else config/robots/hrp2/hrp2.yaml)");
  return [o] { return view(*o); };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(view, "view", "serve a web viewer of a plan, run, replay or motion",
                          setup_view);

}  // namespace mcpc::app
