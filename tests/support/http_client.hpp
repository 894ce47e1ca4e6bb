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

/// A plain TCP connection to 127.0.0.1:port for requests a well-behaved client would not send
/// (malformed framing, a header without its body yet), read back as raw bytes.
class RawConnection {
  public:
    explicit RawConnection(unsigned short port);
    ~RawConnection();
    RawConnection(const RawConnection &) = delete;
    RawConnection &operator=(const RawConnection &) = delete;

    bool connected() const { return fd_ >= 0; }
    /// Sends all of `bytes`; false if the connection failed (reset, closed).
    bool send(const std::string &bytes);
    /// Reads until what arrived (since the last take()) contains `marker`, the server closes the
    /// connection, or `timeout` passes; returns everything not yet taken.
    std::string read_until(const std::string &marker, std::chrono::milliseconds timeout);
    /// Reads until the server closes the connection or `timeout` passes.
    std::string read_to_close(std::chrono::milliseconds timeout);
    /// Whether the server closed the connection (end of stream or reset) during a read.
    bool closed() const { return closed_; }
    /// Drops the first `n` bytes read.
    void take(std::size_t n) { pending_.erase(0, n); }

  private:
    bool read_some(std::chrono::steady_clock::time_point until);
    int fd_ = -1;
    bool closed_ = false;
    std::string pending_;
};

/// One parsed response from raw bytes: the status, lower-case headers and the body (by
/// Content-Length), and how many bytes it took; status 0 when `bytes` holds no whole response.
struct RawResponse {
    int status = 0;
    std::map<std::string, std::string> headers;
    std::string body;
    std::size_t size = 0;
    /// A header's value ("" when absent); `name` in lower case.
    std::string header(const std::string &name) const {
        const auto it = headers.find(name);
        return it == headers.end() ? "" : it->second;
    }
};
RawResponse parse_response(const std::string &bytes, bool head = false);

/// A dot3d started as a child process on a free port; killed (SIGKILL) on destruction if still
/// running.
class ServerProcess {
  public:
    /// Starts build/bin/dot3d (DOT3D_BIN from CMake) with these extra flags and waits until it
    /// listens (its /healthz answers). Environment entries are "NAME=value". "{port}" in a flag
    /// is replaced by the port chosen (e.g. "--listen", "0.0.0.0:{port}").
    explicit ServerProcess(const std::vector<std::string> &flags = {},
                           const std::vector<std::string> &env = {});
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
