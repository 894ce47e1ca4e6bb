#pragma once
// Async jobs (POST /v1/jobs) held in this process: the JobStore of records (status, result,
// bounded in time, count and bytes) and InProcessJobs, the AsyncJobs store (async_jobs.hpp) over
// it that queues its jobs on the render pool.

#include "async_jobs.hpp"
#include "config.hpp"
#include "errors.hpp"
#include "render_pool.hpp"

#include "dot3/render.hpp"
#include "dot3/result.hpp"

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace dot3::server {

/// The in-process store's records: status and result of each job, bounded in time, count and
/// bytes, and the Idempotency-Keys naming them. InProcessJobs holds one; a class of its own so
/// that its bounds are tested without render workers.
class JobStore {
  public:
    /// Finished jobs are kept `keep`, `max_jobs` jobs at most, and their results `max_bytes` at
    /// most in all (the oldest finished out first).
    JobStore(std::chrono::seconds keep, std::size_t max_jobs, std::size_t max_bytes)
        : keep_(keep), max_jobs_(max_jobs), max_bytes_(max_bytes) {}

    /// A new queued job; its id is 128 bits from the kernel's CSPRNG, in hex (random_id.hpp).
    std::string create();
    /// The same under an Idempotency-Key, atomically. `fingerprint` names the request (a hash of
    /// what decides its result): the key's job with the same fingerprint is replayed, one with
    /// another is a conflict; a key whose job is gone names nothing. `key` arrives already scoped
    /// to its client (service.cpp).
    JobClaim create(const std::string &key, const std::string &fingerprint);
    /// Forgets what an Idempotency-Key names.
    void forget_key(const std::string &key);
    /// Moves a queued job to running; false if it was cancelled (or is unknown).
    bool start(const std::string &id);
    /// Stores a finished job's PNG and drops the oldest finished jobs until the results fit the
    /// byte budget again. Precondition: png.size() <= max_bytes() (a larger result is failed
    /// before it gets here: check_result_size).
    void finish(const std::string &id, std::string png, std::vector<std::string> notes = {});
    /// Records how a queued or running job failed (GET /v1/jobs/{id}/result answers with it).
    void fail(const std::string &id, HttpError error);
    /// Cancels a queued or running job (its result is dropped), or deletes a finished one.
    /// Returns false when the id is unknown.
    bool cancel(const std::string &id);
    /// A job's record; with `with_result` its PNG too (shared, not copied), else `result` is null
    /// (a status poll reads no bytes).
    std::optional<JobRecord> get(const std::string &id, bool with_result);
    int size();
    /// Bytes of the results held now.
    std::size_t result_bytes();
    std::size_t max_bytes() const { return max_bytes_; }

  private:
    using Jobs = std::map<std::string, JobRecord>;
    void expire_locked();
    Jobs::iterator erase_locked(Jobs::iterator it);
    /// The finished job that finished first (only those holding a result with `with_result`).
    Jobs::iterator oldest_finished_locked(bool with_result);
    std::chrono::seconds keep_;
    std::size_t max_jobs_;
    std::size_t max_bytes_;
    std::size_t bytes_ = 0; ///< the sizes of the results in jobs_
    std::mutex mutex_;
    Jobs jobs_;
    struct Key {
        std::string id, fingerprint;
    };
    std::map<std::string, Key> keys_; ///< Idempotency-Key -> the job and request it names
};

/// Jobs kept in this process (without --jobs-redis): rendered by this replica's workers, lost
/// when it stops. Bounded by --job-keep, --max-jobs and --max-job-bytes.
class InProcessJobs final : public AsyncJobs {
  public:
    /// `pool` must outlive the store and be shut down before it goes (its jobs write here).
    InProcessJobs(const Config &config, RenderPool &pool, Renderer render);

    /// Besides AsyncJobs::submit's answers: queue_full (429) or not_ready (503) when the render
    /// pool takes no more jobs, the job (and its key) then forgotten.
    Result<JobClaim, HttpError> submit(JobInput job, const std::string &key,
                                       const std::string &fingerprint) override;
    /// Never fails.
    Result<std::optional<JobRecord>, HttpError> get(const std::string &id,
                                                    bool with_result) override;
    /// Never fails.
    Result<bool, HttpError> cancel(const std::string &id) override;
    /// Always reachable.
    std::optional<std::string> unreachable() const override { return std::nullopt; }
    /// Nothing to stop: the render pool's shutdown ends what is queued.
    void stop_taking() override {}
    /// The jobs held; rendered jobs are not counted.
    JobCounts counts() override { return {store_.size(), std::nullopt}; }

  private:
    /// Queues job `id` (already in store_) on the render pool.
    RenderPool::Submit queue(const std::string &id, JobInput job);

    RenderPool &pool_;
    Renderer render_;
    JobStore store_;
};

/// Whether a result of `bytes` bytes fits a job store holding `max_bytes` of results at most:
/// too_large (413) naming both numbers when it never could.
Status check_result_size(std::size_t bytes, std::size_t max_bytes);

} // namespace dot3::server
