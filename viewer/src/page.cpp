#include "mcpc/viewer/page.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>
#include <vector>

namespace mcpc::viewer {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The page's files, by their name under viewer/static/; the server serves these and no others.
constexpr std::array<const char*, 4> page_files = {
    "viewer.js", "viewer.css", "vendor/three-urdf.min.js", "vendor/plotly-basic.min.js"};

std::string read_file(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file)
    throw ViewerError(path.string() + ": cannot read the viewer's file (is viewer/static/ there?)");
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

void replace(std::string& text, const std::string& marker, const std::string& with) {
  const auto at = text.find(marker);
  if (at == std::string::npos) throw ViewerError("viewer/static/index.html lacks " + marker);
  text.replace(at, marker.size(), with);
}

// JSON inside <script>: every '<' escaped (it can only occur inside strings), so that no
// "</script>" or "<!--" in a file name or URDF ends the element.
std::string script_json(const json& data) {
  const std::string text = data.dump(-1, ' ', false, json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size() + 64);
  for (const char c : text) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

// A script inlined into the page: "</script" cannot occur in it (the vendored files have none,
// viewer/vendor/update keeps it so; checked here).
std::string inline_script(const std::string& name) {
  std::string code = read_file(static_dir() / name);
  std::string lower = code;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (lower.find("</script") != std::string::npos)
    throw ViewerError("viewer/static/" + name + " contains </script and cannot be inlined");
  return "<script>\n" + code + "\n</script>\n";
}

std::string base64(const std::string& bytes) {
  static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += alphabet[(v >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += alphabet[(v >> 18) & 63];
    out += alphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? alphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string plots_section(const fs::path& dir) {
  std::vector<fs::path> pngs;
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec)) return "";
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".png") pngs.push_back(entry.path());
  }
  if (pngs.empty()) return "";
  std::sort(pngs.begin(), pngs.end());
  std::string html = "<section id=\"plots\"><h2>Plots</h2>\n";
  for (const auto& png : pngs) {
    const std::string name = html_escape(png.filename().string());
    html += "<figure><img alt=\"" + name + "\" src=\"data:image/png;base64," +
            base64(read_file(png)) + "\"><figcaption>" + name + "</figcaption></figure>\n";
  }
  return html + "</section>\n";
}

}  // namespace

fs::path static_dir() {
  return fs::path(MCPC_VIEWER_STATIC_DIR);
}

std::optional<std::string> static_file(const std::string& name) {
  if (std::find(page_files.begin(), page_files.end(), name) == page_files.end())
    return std::nullopt;
  return read_file(static_dir() / name);
}

std::string render_page(const json& data, PageMode mode, const fs::path& plots_dir) {
  std::string page = read_file(static_dir() / "index.html");
  const bool inline_all = mode == PageMode::self_contained;
  replace(page, "<!--mcpc:style-->",
          inline_all ? "<style>\n" + read_file(static_dir() / "viewer.css") + "</style>"
                     : "<link rel=\"stylesheet\" href=\"static/viewer.css\">");
  std::string scripts;
  for (const char* name : {"vendor/three-urdf.min.js", "vendor/plotly-basic.min.js"}) {
    scripts += inline_all ? inline_script(name)
                          : "<script src=\"static/" + std::string(name) + "\"></script>\n";
  }
  scripts += "<script>window.MCPC_DATA = " + script_json(data) + ";</script>\n";
  scripts +=
      inline_all ? inline_script("viewer.js") : "<script src=\"static/viewer.js\"></script>\n";
  replace(page, "<!--mcpc:scripts-->", scripts);
  replace(page, "<!--mcpc:plots-->", inline_all ? plots_section(plots_dir) : "");
  return page;
}

fs::path write_report(const fs::path& input, const fs::path& output, const ViewOptions& options) {
  std::error_code ec;
  const bool is_dir = fs::is_directory(input, ec);
  const fs::path target = !output.empty() ? output
                          : is_dir        ? input / "report.html"
                                          : fs::path("report.html");
  json data;
  std::string failure;
  try {
    data = load_view_data(input, options);
  } catch (const ViewerError& error) {
    failure = error.what();
    data = error_view_data(input, failure);
  }
  const std::string page = render_page(data, PageMode::self_contained, is_dir ? input : fs::path());
  if (!target.parent_path().empty()) fs::create_directories(target.parent_path(), ec);
  std::ofstream file(target, std::ios::binary);
  if (!file) throw ViewerError(target.string() + ": cannot write the report");
  file << page;
  file.close();
  if (!file) throw ViewerError(target.string() + ": writing the report failed");
  if (!failure.empty())
    throw ViewerError(failure + " (the report " + target.string() + " says so)");
  return target;
}

bool write_output_report(const fs::path& dir, std::ostream& log) {
  try {
    const fs::path written = write_report(dir);
    log << "report: " << written.string() << " (open it in a browser)\n";
    return true;
  } catch (const std::exception& error) {
    log << "report: not written: " << error.what() << "\n";
    return false;
  }
}

}  // namespace mcpc::viewer
