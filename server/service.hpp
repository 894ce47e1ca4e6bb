#pragma once
// The request logic of dot3d: turns a request into a response, handing work to the render pool.
// Independent of the socket code, so every route is one plain function.

#include "config.hpp"
#include "errors.hpp"
#include "job_store.hpp"
#include "metrics.hpp"
#include "redis_jobs.hpp"
#include "render_pool.hpp"
#include "scene_cache.hpp"

#include "dot3/render.hpp"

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
    void begin_shutdown() {
        shutting_down_.store(true);
        if (redis_) redis_->stop_taking();
    }
    bool shutting_down() const { return shutting_down_.load(); }

    RenderPool &pool() { return pool_; }
    const Config &config() const { return config_; }

  private:
    enum class Work { render, tangents, lint };
    void route(const Request &request, Responder &respond);
    void submit(Work work, JobInput job, const Request &request, Responder respond, const std::string &etag);
    void submit_async(JobInput job, const Request &request, Responder &respond);
    /// Runs a job on a worker; every stage stops at `deadline` (503 render_deadline) and stays
    /// within the request memory budget (413 too_large).
    Response run(Work work, const JobInput &job, RenderContext &context, unsigned version, bool keep_alive,
                 const std::string &etag, RenderPool::Clock::time_point deadline);
    /// The loading limits and budget of one request that must stop at `deadline`.
    LoadLimits limits_for(RenderPool::Clock::time_point deadline) const;
    Response readyz(const Request &request);
    bool authorized(const Request &request) const;

    Config config_;
    RenderPool pool_;
    Metrics metrics_;
    JobStore jobs_;
    SceneCache scenes_;
    std::unique_ptr<RedisJobs> redis_; ///< set with --jobs-redis: jobs_ is then unused
    std::atomic<bool> shutting_down_{false};
};

/// The OpenAPI 3 document served at /openapi.json.
const std::string &openapi_json();

} // namespace dot3::server
