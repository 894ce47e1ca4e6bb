#pragma once
// Async jobs (POST /v1/jobs) held in this process: status, result, bounded in time, count and
// bytes.

#include "errors.hpp"

#include "dot3/result.hpp"

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace dot3::server {

struct JobRecord {
    std::string id;
    std::string status = "queued"; ///< queued, running, done, failed, cancelled
    HttpError error;               ///< how it failed, once failed
    /// PNG bytes once done, shared (never copied) with whoever fetched them; null in a status-only
    /// read.
    std::shared_ptr<const std::string> result;
    int attempts = 0;    ///< Redis store: deliveries to a replica
    int completions = 0; ///< Redis store: finishes recorded (0 or 1)
    std::string replica; ///< Redis store: the replica that took (and finished) it
    std::chrono::steady_clock::time_point finished;
};

/// What rendering an async job gave: its PNG, or how it failed (the job's status and result
/// answer with that HttpError).
using JobOutcome = Result<std::string, HttpError>;

/// What submitting under an Idempotency-Key did.
struct JobClaim {
    enum class Outcome {
        created,  ///< a new job, now named by the key
        replayed, ///< the job the key already names, submitted with the same request
        conflict, ///< the key names a kept job of a different request (id is empty)
    };
    Outcome outcome = Outcome::created;
    std::string id;
};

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
    void finish(const std::string &id, std::string png);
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

/// Whether a result of `bytes` bytes fits a job store holding `max_bytes` of results at most:
/// too_large (413) naming both numbers when it never could.
Status check_result_size(std::size_t bytes, std::size_t max_bytes);

} // namespace dot3::server
