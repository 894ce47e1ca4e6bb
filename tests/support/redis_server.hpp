#pragma once
// Test support: a real redis-server child process on a free loopback port, in its own temporary
// folder, persisting nothing. redis-server comes with the test packages (scripts/deps.sh).

#include <string>
#include <sys/types.h>

namespace dot3::test {

class RedisServer {
  public:
    /// Starts redis-server (from PATH) and waits until it accepts connections.
    RedisServer();
    /// Stops it (SIGTERM, then SIGKILL) and removes its folder.
    ~RedisServer();
    RedisServer(const RedisServer &) = delete;
    RedisServer &operator=(const RedisServer &) = delete;

    bool started() const { return port_ != 0; }
    unsigned short port() const { return port_; }
    /// redis://127.0.0.1:PORT, for --jobs-redis.
    std::string url() const;
    /// What redis-server printed so far.
    std::string log() const;

  private:
    pid_t pid_ = -1;
    unsigned short port_ = 0;
    std::string dir_;
};

} // namespace dot3::test
