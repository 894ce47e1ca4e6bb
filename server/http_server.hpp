#pragma once
// The socket side of dot3d, shaped like Boost.Beast's advanced server example: a listener that
// accepts connections and one http_session per connection, each on its own strand.

#include "service.hpp"

#include <boost/asio/io_context.hpp>

#include <atomic>
#include <memory>

namespace dot3::server {

/// Accepts connections on config.host:config.port and serves them with `service`.
class HttpServer {
  public:
    HttpServer(boost::asio::io_context &ioc, Service &service);
    ~HttpServer();

    /// Binds and starts accepting; invalid_argument (or io_failed) when the address cannot be used.
    Status start();
    /// The port actually bound (useful with port 0).
    unsigned short port() const;
    /// Graceful shutdown: stops accepting new connections and closes the kept-alive ones that
    /// are between requests. Every other connection finishes reading its request, which is
    /// served and answered with `Connection: close`; connections() then falls to 0.
    void begin_drain();
    /// Connections open right now, and requests read but not yet answered.
    int connections() const;
    int requests_in_progress() const;

    struct State;

  private:
    std::shared_ptr<State> state_;
};

} // namespace dot3::server
