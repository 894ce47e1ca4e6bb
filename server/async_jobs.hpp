#pragma once
// Async jobs (POST /v1/jobs): the AsyncJobs interface that the job routes, /readyz, /metrics and
// shutdown (service.cpp) talk to, and what it hands back. Two stores are behind it: this process
// (InProcessJobs, job_store.hpp) and Redis with --jobs-redis (RedisJobs, redis_jobs.hpp).

#include "config.hpp"
#include "errors.hpp"
#include "render_pool.hpp"

#include "dot3/render.hpp"
#include "dot3/result.hpp"

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace dot3::server {

struct JobRecord {
    std::string id;
    std::string status = "queued"; ///< queued, running, done, failed, cancelled
    HttpError error;               ///< how it failed, once failed
    /// PNG bytes once done, shared (never copied) with whoever fetched them; null in a status-only
    /// read.
    std::shared_ptr<const std::string> result;
    /// What the render said of the asset once done (X-Dot3-Notes: what was skipped or read
    /// leniently), in the status too.
    std::vector<std::string> notes;
    /// What the Redis store counts of a job's deliveries to replicas (the in-process store has
    /// none to count, and leaves this empty).
    struct Deliveries {
        int attempts = 0;    ///< deliveries to a replica
        int completions = 0; ///< finishes recorded (0 or 1)
        std::string replica; ///< the replica that took (and finished) it
    };
    std::optional<Deliveries> deliveries;
    std::chrono::steady_clock::time_point finished;
};

/// What rendering an async job made: the image and the render's notes.
struct JobResult {
    std::string bytes;
    std::vector<std::string> notes;
};

/// What rendering an async job gave: its image, or how it failed (the job's status and result
/// answer with that HttpError).
using JobOutcome = Result<JobResult, HttpError>;

/// What submitting a job did.
struct JobClaim {
    enum class Outcome {
        created,  ///< a new job (named by the Idempotency-Key, when there is one)
        replayed, ///< the job the key already names, submitted with the same request
        conflict, ///< the key names a kept job of a different request (id is empty)
    };
    Outcome outcome = Outcome::created;
    std::string id;
};

/// What /metrics shows of a job store.
struct JobCounts {
    int stored = 0; ///< jobs this replica's store holds (dot3_jobs_stored)
    /// Jobs this replica rendered to completion, where the store counts them
    /// (dot3_jobs_rendered_total).
    std::optional<long long> rendered;
};

/// Where async jobs are kept and how they reach the render workers. Every method may be called
/// from any thread. Failures are answers as the job routes give them: jobs_unavailable when the
/// store cannot be reached, queue_full or not_ready when a job cannot be queued.
class AsyncJobs {
  public:
    /// Renders a job on a worker (Service::render_job); never throws.
    using Renderer = std::function<JobOutcome(const JobInput &, RenderContext &)>;

    virtual ~AsyncJobs() = default;

    /// Queues a job; its id is 128 bits from the kernel's CSPRNG, in hex (random_id.hpp). With an
    /// Idempotency-Key (`key`, already scoped to its client by service.cpp; empty for none), the
    /// job the key names while it is kept is answered instead: replayed when its request had the
    /// same `fingerprint` (a hash of what decides its result), conflict (no id) when another. The
    /// check and the queueing are atomic.
    virtual Result<JobClaim, HttpError> submit(JobInput job, const std::string &key,
                                               const std::string &fingerprint) = 0;
    /// A job's record; with `with_result` its PNG too (shared, not copied), else `result` is null
    /// (a status poll reads no bytes). Nothing when the id is unknown.
    virtual Result<std::optional<JobRecord>, HttpError> get(const std::string &id,
                                                            bool with_result) = 0;
    /// Cancels a queued or running job (its result is dropped), or deletes a finished one; false
    /// when the id is unknown.
    virtual Result<bool, HttpError> cancel(const std::string &id) = 0;
    /// Why the store cannot be reached now (/readyz then answers 503 not_ready), or nothing.
    virtual std::optional<std::string> unreachable() const = 0;
    /// Stops taking jobs to render (at shutdown); what is being rendered still finishes.
    virtual void stop_taking() = 0;
    virtual JobCounts counts() = 0;
};

/// The store `config` names: Redis with --jobs-redis, else this process. Its jobs render on
/// `pool`'s workers through `render`; `pool` must outlive the store.
std::unique_ptr<AsyncJobs> make_async_jobs(const Config &config, RenderPool &pool,
                                           AsyncJobs::Renderer render);

} // namespace dot3::server
