#pragma once
// Test support: a plain synchronous HTTP/1.1 client over loopback, and a dot3d child process.

#include <boost/beast/http.hpp>

#include <chrono>
#include <map>
#include <string>
#include <sys/types.h>
#include <vector>

namespace dot3::test {

struct HttpResult {
    int status = 0;
    std::string body;
    std::map<std::string, std::string> headers; ///< lower-case names
    std::string error;                          ///< non-empty if no response arrived
};

/// One request on a fresh connection to 127.0.0.1:port.
HttpResult http_request(unsigned short port, const std::string &method, const std::string &target,
                        const std::string &body = "", const std::string &content_type = "",
                        const std::map<std::string, std::string> &headers = {},
                        std::chrono::milliseconds timeout = std::chrono::seconds(60));

/// A dot3d started as a child process on a free port; killed (SIGKILL) on destruction if still
/// running.
class ServerProcess {
  public:
    /// Starts build/bin/dot3d (DOT3D_BIN from CMake) with these extra flags and waits until it
    /// listens (its /healthz answers). Environment entries are "NAME=value".
    explicit ServerProcess(std::vector<std::string> flags = {}, std::vector<std::string> env = {});
    ~ServerProcess();
    ServerProcess(const ServerProcess &) = delete;
    ServerProcess &operator=(const ServerProcess &) = delete;

    unsigned short port() const { return port_; }
    pid_t pid() const { return pid_; }
    bool started() const { return port_ != 0; }
    /// Waits until /readyz is 200 or the timeout passes; returns whether it became ready.
    bool wait_ready(std::chrono::milliseconds timeout = std::chrono::seconds(60));
    /// Sends a signal.
    void signal(int sig);
    /// Waits for the process to exit; returns its exit status, or -1 on timeout (then kills it),
    /// or 128+N if a signal N ended it.
    int wait_exit(std::chrono::milliseconds timeout = std::chrono::seconds(30));
    /// Everything the server wrote to stderr so far.
    std::string log() const;

  private:
    pid_t pid_ = -1;
    unsigned short port_ = 0;
    std::string log_path_;
};

/// A port that was free a moment ago.
unsigned short free_port();

} // namespace dot3::test
