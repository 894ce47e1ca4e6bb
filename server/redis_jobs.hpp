#pragma once
// Async jobs in Redis (--jobs-redis): any replica accepts a job, any replica's workers take it,
// any replica answers its status and result. The queue is a Redis Stream read through one
// consumer group: a replica takes a job with XREADGROUP, keeps it claimed while it renders
// (XCLAIM refreshes its idle time), and acknowledges it when the result is stored. A job whose
// replica died stays pending; after the visibility timeout another replica takes it over with
// XAUTOCLAIM. Completion is one Lua script that records only the first finish, so a job is
// rendered to completion at most once; renders are deterministic, so a re-run after a crash gives
// the same bytes. Job status, input and result expire (TTL).
//
// Keys: dot3:jobs (the stream, group "dot3d"), dot3:job:{id} (a hash: status, attempts,
// completions, replica, error), dot3:input:{id} (the job's input), dot3:result:{id} (the PNG),
// dot3:idem:{scope}:{key} (an Idempotency-Key: "ID FINGERPRINT").

#include "async_jobs.hpp"
#include "config.hpp"
#include "redis.hpp"
#include "render_pool.hpp"

#include "dot3/render.hpp"

#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

namespace dot3::server {

/// JobInput as bytes and back (the Redis copy of a job's input).
std::string encode_job(const JobInput &job);
std::optional<JobInput> decode_job(std::string_view bytes);

class RedisJobs final : public AsyncJobs {
  public:
    RedisJobs(const Config &config, RenderPool &pool, Renderer render);
    ~RedisJobs() override;
    RedisJobs(const RedisJobs &) = delete;
    RedisJobs &operator=(const RedisJobs &) = delete;

    /// Queues a job, or answers jobs_unavailable when Redis cannot be reached. The idempotency
    /// check and the queueing are one Lua script.
    Result<JobClaim, HttpError> submit(JobInput job, const std::string &key,
                                       const std::string &fingerprint) override;
    /// jobs_unavailable when Redis cannot be reached.
    Result<std::optional<JobRecord>, HttpError> get(const std::string &id,
                                                    bool with_result) override;
    /// jobs_unavailable when Redis cannot be reached.
    Result<bool, HttpError> cancel(const std::string &id) override;
    /// Why the last contact with Redis failed, or nothing when it worked.
    std::optional<std::string> unreachable() const override;
    /// Stops taking jobs from the stream (at shutdown; what is taken still finishes and is
    /// acknowledged, what is not finished stays pending for another replica).
    void stop_taking() override;
    /// Nothing stored here; the jobs this replica rendered to completion (the first finish of
    /// each).
    JobCounts counts() override { return {0, rendered_.load()}; }

  private:
    void consume();
    void take(RedisConnection &c, const std::string &message, const std::string &id);
    void finish(const std::string &id, const std::string &message, const JobOutcome &outcome);
    void set_unhealthy(const std::string &why);
    Result<RedisReply> request(const std::vector<std::string> &args);

    Config config_;
    RedisAddress address_;
    RenderPool &pool_;
    Renderer render_;
    std::string consumer_;
    mutable std::mutex mutex_; // guards requests_ (the request-path connection), reason_, taken_
    std::unique_ptr<RedisConnection> requests_;
    std::string reason_;
    std::set<std::string> taken_; // stream messages this replica is working on
    std::atomic<bool> healthy_{false}, stop_{false};
    std::atomic<int> working_{0};
    std::atomic<long long> rendered_{0};
    std::thread consumer_thread_;
};

} // namespace dot3::server
