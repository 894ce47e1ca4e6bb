#pragma once
// Async jobs (POST /v1/jobs) held in this process: status, result, bounded in time and count.

#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace dot3::server {

struct JobRecord {
    std::string id;
    std::string status = "queued"; ///< queued, running, done, failed, cancelled
    std::string error_code, error_message;
    int error_status = 0;
    std::string result;            ///< PNG bytes once done
    int attempts = 0;              ///< Redis store: deliveries to a replica
    int completions = 0;           ///< Redis store: finishes recorded (0 or 1)
    std::string replica;           ///< Redis store: the replica that took (and finished) it
    std::chrono::steady_clock::time_point finished;
};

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
    JobStore(std::chrono::seconds keep, std::size_t max_jobs) : keep_(keep), max_jobs_(max_jobs) {}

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
    void finish(const std::string &id, std::string png);
    void fail(const std::string &id, int status, std::string code, std::string message);
    /// Cancels a queued or running job (its result is dropped), or deletes a finished one.
    /// Returns false when the id is unknown.
    bool cancel(const std::string &id);
    std::optional<JobRecord> get(const std::string &id);
    int size();

  private:
    void expire_locked();
    std::chrono::seconds keep_;
    std::size_t max_jobs_;
    std::mutex mutex_;
    std::map<std::string, JobRecord> jobs_;
    struct Key {
        std::string id, fingerprint;
    };
    std::map<std::string, Key> keys_; ///< Idempotency-Key -> the job and request it names
};

} // namespace dot3::server
