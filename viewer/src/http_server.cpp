#include "mcpc/viewer/http_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <stdexcept>
#include <vector>

namespace mcpc::viewer {
namespace {

constexpr std::size_t max_request_bytes = 16 * 1024;

std::string reason(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 400:
      return "Bad Request";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 500:
      return "Internal Server Error";
    default:
      return "Error";
  }
}

// Blocking write of the whole buffer (loopback: the browser reads as fast as we write).
void send_all(int fd, const std::string& bytes) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the client went away
    sent += static_cast<std::size_t>(n);
  }
}

void respond(int fd, const std::string& request, const HttpServer::Handler& handler) {
  const auto line_end = request.find("\r\n");
  const std::string line = request.substr(0, line_end);
  const auto first = line.find(' ');
  const auto second = line.find(' ', first + 1);
  HttpResponse response;
  bool head = false;
  if (first == std::string::npos || second == std::string::npos) {
    response = {400, "text/plain", "bad request\n"};
  } else {
    const std::string method = line.substr(0, first);
    std::string path = line.substr(first + 1, second - first - 1);
    path = path.substr(0, path.find_first_of("?#"));
    head = method == "HEAD";
    if (method != "GET" && !head) {
      response = {405, "text/plain", "only GET and HEAD\n"};
    } else {
      try {
        response = handler(path);
      } catch (const std::exception& error) {
        response = {500, "text/plain", std::string("error: ") + error.what() + "\n"};
      }
    }
  }
  std::string header = "HTTP/1.1 " + std::to_string(response.status) + " " +
                       reason(response.status) + "\r\nContent-Type: " + response.content_type +
                       "\r\nContent-Length: " + std::to_string(response.body.size()) +
                       "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
  send_all(fd, head ? header : header + response.body);
}

}  // namespace

HttpServer::HttpServer(int port) {
  if (port < 0 || port > 65535)
    throw std::runtime_error("port " + std::to_string(port) + ": not 0..65535");
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  const int yes = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = htons(static_cast<uint16_t>(port));
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
      ::listen(listen_fd_, 16) != 0) {
    const std::string why = std::strerror(errno);
    ::close(listen_fd_);
    throw std::runtime_error("cannot listen on 127.0.0.1:" + std::to_string(port) + ": " + why);
  }
  socklen_t length = sizeof address;
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length);
  port_ = ntohs(address.sin_port);
}

HttpServer::~HttpServer() {
  if (listen_fd_ >= 0) ::close(listen_fd_);
}

void HttpServer::serve(const Handler& handler, const std::atomic<bool>& stop) {
  std::map<int, std::string> clients;  // fd -> request bytes so far
  std::vector<pollfd> fds;
  while (!stop.load()) {
    fds.clear();
    fds.push_back({listen_fd_, POLLIN, 0});
    for (const auto& [fd, bytes] : clients) fds.push_back({fd, POLLIN, 0});
    const int ready = ::poll(fds.data(), fds.size(), 200);
    if (ready < 0 && errno != EINTR)
      throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
    if (ready <= 0) continue;
    if (fds[0].revents & POLLIN) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd >= 0) clients[fd];
    }
    for (std::size_t i = 1; i < fds.size(); ++i) {
      if (fds[i].revents == 0) continue;
      const int fd = fds[i].fd;
      char buffer[4096];
      const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
      std::string& request = clients[fd];
      if (n > 0) request.append(buffer, static_cast<std::size_t>(n));
      const bool complete = request.find("\r\n\r\n") != std::string::npos;
      if (complete) respond(fd, request, handler);
      if (complete || n <= 0 || request.size() > max_request_bytes) {
        ::close(fd);
        clients.erase(fd);
      }
    }
  }
  for (const auto& [fd, bytes] : clients) ::close(fd);
}

}  // namespace mcpc::viewer
