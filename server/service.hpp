#pragma once
// The request logic of dot3d: turns a request into a response, handing work to the render pool.
// Independent of the socket code, so every route is one plain function.

#include "asset_store.hpp"
#include "async_jobs.hpp"
#include "config.hpp"
#include "errors.hpp"
#include "metrics.hpp"
#include "render_pool.hpp"
#include "request_checks.hpp"
#include "scene_cache.hpp"

#include "dot3/render.hpp"

#include <atomic>
#include <functional>
#include <memory>
#include <optional>

namespace dot3::server {

/// What a route's work made: the body of its 200 and the body's type. Only the HTTP-facing code
/// turns it into a Response; an async job keeps its bytes.
struct Artifact {
    const char *content_type = "application/octet-stream";
    std::string bytes;
    std::vector<std::string> notes; ///< the X-Dot3-Notes header (notes.hpp); none when empty
};

class Service {
  public:
    /// Called exactly once per request with its response, on any thread.
    using Responder = std::function<void(Response)>;

    explicit Service(const Config &config);

    /// Reads back a directory asset store (--asset-store-dir); io_failed when it cannot be made
    /// or read. Called once, before serving.
    Status open_assets() { return assets_.open(); }

    void handle(const Request &request, Responder respond);

    /// The answer to a request that its header alone decides (check_request_header: framing,
    /// Origin and Host, route, method, token, Content-Type), or nothing when its body should be
    /// read and the request handled. Needs no body, so the HTTP layer asks before reading one.
    std::optional<Response> precheck(const RequestHeader &header, HeaderContext context) const {
        return check_request_header(header, config_, context);
    }

    /// Gives an answer the HTTP layer decided on its own (a malformed or refused request, a
    /// timeout) the request id, metrics and JSON log line every handle() answer gets. `header` is
    /// what was parsed of the request (null when nothing was); `start` is when reading it began.
    Response answer_early(const RequestHeader *header, Response response,
                          std::chrono::steady_clock::time_point start);

    /// From now on /readyz answers 503 (load balancers route away) and the job store takes no
    /// more jobs to render (AsyncJobs::stop_taking); requests on connections already accepted are
    /// still served (HttpServer::begin_drain).
    void begin_shutdown() {
        shutting_down_.store(true);
        jobs_->stop_taking();
    }
    bool shutting_down() const { return shutting_down_.load(); }

    RenderPool &pool() { return pool_; }
    const Config &config() const { return config_; }

  private:
    enum class Work { render, tangents, lint };
    struct Exchange;
    /// A work request's model when it names a stored asset (asset=ID): found by id, through the
    /// scene cache. `gone` is set when the asset was evicted between the request's check and its
    /// work (the answer is then 404 asset_unknown).
    struct StoredModel {
        std::string scope, id;
        bool gone = false;
    };
    /// Routing a request, step by step: route() tries the public routes (probes, metrics,
    /// OpenAPI, the preview page: route_public, false when the path is none of them), then,
    /// behind the token, the samples, one async job and the work routes. A step that takes the
    /// request answers it exactly once.
    void route(const Request &request, Responder &respond);
    bool route_public(const Exchange &x);
    static void serve_web_file(const Exchange &x);
    static void serve_samples(const Exchange &x);
    void serve_job(const Exchange &x);
    void serve_work(const Exchange &x);
    /// /v1/assets (upload), /v1/assets/{id} (metadata, PUT, DELETE), /v1/assets/{id}/render.
    void serve_assets(const Exchange &x);
    void upload_asset(const Exchange &x, const std::string &put_id);
    void render_asset(const Exchange &x, const std::string &id);
    /// The query and body of a work route as a job, or nothing when they were answered with an
    /// error. With asset=ID, `stored` names the asset (the job's body stays empty, for /v1/jobs
    /// it is the asset's model).
    std::optional<JobInput> read_job(const Exchange &x, std::shared_ptr<StoredModel> &stored);
    void submit(Work work, JobInput job, const Request &request, const Responder &respond,
                const std::string &etag, const std::shared_ptr<StoredModel> &stored = nullptr,
                bool immutable = false);
    void submit_async(JobInput job, const Request &request, Responder &respond);
    /// Runs a job on a worker; every stage stops at `deadline` (503 render_deadline) and stays
    /// within the request memory budget (413 too_large). An exception is an internal error.
    Result<Artifact> run(Work work, const JobInput &job, RenderContext &context,
                         RenderPool::Clock::time_point deadline, StoredModel *stored = nullptr);
    Result<Artifact> run_tangents(const JobInput &job, const LoadLimits &limits,
                                  StoredModel *stored);
    Result<Artifact> run_lint(const JobInput &job, const LoadLimits &limits, StoredModel *stored);
    Result<Artifact> run_render(const JobInput &job, RenderContext &context,
                                const LoadLimits &limits, StoredModel *stored);
    /// The job's scene: the body's through the scene cache, or the stored asset's by its id.
    Result<std::shared_ptr<SceneCache::Entry>>
    scene_of(const JobInput &job, const LoadLimits &limits, StoredModel *stored);
    /// An async job's render, within --render-deadline: its PNG, or how it failed (too_large when
    /// the PNG is more than a job store holds, check_result_size). The job store's Renderer.
    JobOutcome render_job(const JobInput &job, RenderContext &context);
    /// The loading limits and budget of one request that must stop at `deadline`.
    LoadLimits limits_for(RenderPool::Clock::time_point deadline) const;
    Response readyz(const Request &request);
    void record(Response &res, const std::string &request_id, const std::string &method,
                const std::string &path, std::chrono::steady_clock::time_point start);

    Config config_;
    RenderPool pool_;
    Metrics metrics_;
    SceneCache scenes_;
    AssetStore assets_;
    /// The async jobs' store (in-process, or Redis with --jobs-redis). Last, so that it goes
    /// first: the Redis store's consumer thread stops before what its jobs use.
    std::unique_ptr<AsyncJobs> jobs_;
    std::atomic<bool> shutting_down_{false};
};

/// The OpenAPI 3 document served at /openapi.json.
const std::string &openapi_json();

} // namespace dot3::server
