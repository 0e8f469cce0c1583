// The viewer page (viewer/static/index.html, viewer.js, viewer.css and the vendored three.js,
// urdf-loader and plotly.js) with its data, served by `mcpc view` or written as one
// self-contained report.html by `mcpc report`, `mcpc replay` (and `mcpc plan`, `mcpc run`).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <ostream>
#include <string>

#include "mcpc/viewer/view_data.hpp"

namespace mcpc::viewer {

enum class PageMode {
  served,          // scripts and style by address (/static/...), from `mcpc view`'s server
  self_contained,  // scripts, style and the PNG plots inlined: opens from disk, no server
};

// The page with `data` (load_view_data or error_view_data) embedded. In self_contained mode,
// `plots_dir`'s *.png files are embedded below the charts.
std::string render_page(const nlohmann::json& data, PageMode mode,
                        const std::filesystem::path& plots_dir = {});

// A static file of the page (viewer.js, vendor/plotly-basic.min.js, ...) by its name under
// viewer/static/, for the server; nullopt for any other name.
std::optional<std::string> static_file(const std::string& name);

// The directory the page's files are read from (viewer/static/ of the source tree).
std::filesystem::path static_dir();

// Writes the report of `input` (a plan, run or replay directory, or a file `mcpc view` reads) to
// `output` (default: input/report.html for a directory) and returns its path. On bad input it
// writes a report that shows the error, then throws ViewerError with the same message.
//
// `mcpc plan` and `mcpc run` call write_report(out_dir) once their outputs are written.
std::filesystem::path write_report(const std::filesystem::path& input,
                                   const std::filesystem::path& output = {},
                                   const ViewOptions& options = {});

// For the commands that write an output directory (`mcpc replay`; `mcpc plan` and `mcpc run` when
// they land): writes DIR/report.html and says so on `log`, or says why not. Never throws: a report
// that cannot be written does not fail the command that made the outputs. True when written.
bool write_output_report(const std::filesystem::path& dir, std::ostream& log);

}  // namespace mcpc::viewer
