// Debian's lighttpd as a test's web server: started in the foreground on a free loopback port
// with a document root of its own, its access log read back to count the bytes it served
// (tests/io/http_file_test.cpp, tests/source/copc_view_test.cpp).
#pragma once

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace px::test {

namespace fs = std::filesystem;

inline constexpr const char* kLighttpd = "/usr/sbin/lighttpd";

inline int free_port() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  close(s);
  return ntohs(a.sin_port);
}

inline bool accepts(int port) {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool ok = connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(s);
  return ok;
}

// lighttpd in the foreground (-D) on 127.0.0.1:port, serving root; access log: status, body
// bytes sent, request line.
class Server {
 public:
  Server(fs::path dir, std::string extra = "") : dir_(std::move(dir)), extra_(std::move(extra)) {
    fs::create_directories(dir_ / "root");
    port_ = free_port();
    start();
  }
  ~Server() { stop(); }

  void start() {
    std::ofstream conf(dir_ / "lighttpd.conf");
    conf << "server.modules = (\"mod_accesslog\")\n"
         << "server.document-root = \"" << (dir_ / "root").string() << "\"\n"
         << "server.bind = \"127.0.0.1\"\n"
         << "server.port = " << port_ << "\n"
         << "server.errorlog = \"" << (dir_ / "error.log").string() << "\"\n"
         << "accesslog.filename = \"" << (dir_ / "access.log").string() << "\"\n"
         << "accesslog.format = \"%>s %b %r\"\n"
         << "server.pid-file = \"" << (dir_ / "lighttpd.pid").string() << "\"\n"
         << "mimetype.assign = (\"\" => \"application/octet-stream\")\n"
         << extra_ << "\n";
    conf.close();
    pid_ = fork();
    if (pid_ == 0) {
      const std::string path = (dir_ / "lighttpd.conf").string();
      execl(kLighttpd, kLighttpd, "-D", "-f", path.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    for (int i = 0; i < 200 && !accepts(port_); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  void stop() {  // SIGKILL: connections in flight are cut, not finished
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  void shut_down() {  // SIGTERM: lighttpd finishes, and writes what its log still buffers
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  bool running() const { return pid_ > 0 && accepts(port_); }

  fs::path root() const { return dir_ / "root"; }
  std::string url(const std::string& name) const { return "http://127.0.0.1:" + std::to_string(port_) + "/" + name; }
  // Body bytes the server logged as sent, over every request (after shut_down: lighttpd
  // buffers its log).
  std::uint64_t bytes_served() const {
    std::ifstream log(dir_ / "access.log");
    std::uint64_t total = 0;
    std::string line;
    while (std::getline(log, line)) {
      std::istringstream in(line);
      int status = 0;
      std::string bytes;
      in >> status >> bytes;
      if (bytes != "-") total += std::stoull(bytes);
    }
    return total;
  }

 private:
  fs::path dir_;
  std::string extra_;
  int port_ = 0;
  pid_t pid_ = -1;
};

}  // namespace px::test
