// A small HTTP/1.1 server for `mcpc view`: listens on 127.0.0.1 only, answers GET and HEAD with
// whatever the handler returns, one response per connection (Connection: close). One thread;
// poll() keeps idle connections (a browser's speculative sockets) from blocking the others.
#pragma once

#include <atomic>
#include <functional>
#include <string>

namespace mcpc::viewer {

struct HttpResponse {
  int status = 200;  // 200, 404; 500 when the handler throws
  std::string content_type = "text/html; charset=utf-8";
  std::string body;
};

class HttpServer {
 public:
  using Handler = std::function<HttpResponse(const std::string& path)>;

  // Binds 127.0.0.1:port (0: any free port). Throws std::runtime_error naming the port and the
  // system's reason when it cannot.
  explicit HttpServer(int port);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  int port() const { return port_; }
  std::string address() const { return "http://127.0.0.1:" + std::to_string(port_) + "/"; }

  // Serves until `stop` becomes true (checked at least every 200 ms).
  void serve(const Handler& handler, const std::atomic<bool>& stop);

 private:
  int listen_fd_ = -1;
  int port_ = 0;
};

}  // namespace mcpc::viewer
