#pragma once
// The request logic of dot3d: turns a request into a response, handing renders to the pool.
// Independent of the socket code, so every route is one plain function.

#include "config.hpp"
#include "errors.hpp"
#include "render_pool.hpp"

#include <atomic>
#include <functional>
#include <memory>

namespace dot3::server {

class Service {
  public:
    /// Called exactly once per request with its response, on any thread.
    using Responder = std::function<void(Response)>;

    explicit Service(const Config &config);

    void handle(Request request, Responder respond);

    /// From now on, /v1/* and /readyz answer 503 (shutting down); health stays 200.
    void begin_shutdown() { shutting_down_.store(true); }
    bool shutting_down() const { return shutting_down_.load(); }

    RenderPool &pool() { return pool_; }
    const Config &config() const { return config_; }

  private:
    Response readyz(const Request &request);

    Config config_;
    RenderPool pool_;
    std::atomic<bool> shutting_down_{false};
};

} // namespace dot3::server
