#include "job_store.hpp"

#include "random_id.hpp"

#include <cassert>
#include <utility>

namespace dot3::server {

namespace {

bool is_finished(const JobRecord &r) {
    return r.status != "queued" && r.status != "running";
}

} // namespace

Status check_result_size(std::size_t bytes, std::size_t max_bytes) {
    if (bytes > max_bytes) {
        return Error{ErrorCode::too_large,
                     "the result is " + std::to_string(bytes) +
                         " bytes, more than the job store holds (--max-job-bytes " +
                         std::to_string(max_bytes) + ")"};
    }
    return Ok{};
}

std::string JobStore::create() {
    JobRecord r;
    r.id = random_hex(kJobIdBytes);
    std::lock_guard lock(mutex_);
    expire_locked();
    std::string id = r.id;
    jobs_.emplace(id, std::move(r));
    return id;
}

JobClaim JobStore::create(const std::string &key, const std::string &fingerprint) {
    // The id is drawn before the lock (a system call); unused when the key names a job.
    JobRecord r;
    r.id = random_hex(kJobIdBytes);
    std::lock_guard lock(mutex_);
    expire_locked();
    if (auto it = keys_.find(key); it != keys_.end() && jobs_.count(it->second.id)) {
        if (it->second.fingerprint != fingerprint) {
            return {JobClaim::Outcome::conflict, ""};
        }
        return {JobClaim::Outcome::replayed, it->second.id};
    }
    const std::string id = r.id;
    jobs_.emplace(id, std::move(r));
    keys_[key] = {id, fingerprint};
    if (keys_.size() > 2 * jobs_.size() + 16) {
        for (auto it = keys_.begin(); it != keys_.end();) {
            it = jobs_.count(it->second.id) ? std::next(it) : keys_.erase(it);
        }
    }
    return {JobClaim::Outcome::created, id};
}

void JobStore::forget_key(const std::string &key) {
    std::lock_guard lock(mutex_);
    keys_.erase(key);
}

bool JobStore::start(const std::string &id) {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second.status != "queued") {
        return false;
    }
    it->second.status = "running";
    return true;
}

void JobStore::finish(const std::string &id, std::string png, std::vector<std::string> notes) {
    assert(png.size() <= max_bytes_);
    // The shared copy is made outside the lock; a status poll never waits on it.
    auto result = std::make_shared<const std::string>(std::move(png));
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second.status == "cancelled") {
        return;
    }
    it->second.status = "done";
    it->second.result = std::move(result);
    it->second.notes = std::move(notes);
    it->second.finished = std::chrono::steady_clock::now();
    bytes_ += it->second.result->size();
    // Over the byte budget: drop the oldest finished results first. The newest one fits alone
    // (precondition), so this stops before it.
    while (bytes_ > max_bytes_) {
        auto oldest = oldest_finished_locked(true);
        if (oldest == jobs_.end()) {
            break;
        }
        erase_locked(oldest);
    }
}

void JobStore::fail(const std::string &id, HttpError error) {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second.status == "cancelled") {
        return;
    }
    it->second.status = "failed";
    it->second.error = std::move(error);
    it->second.finished = std::chrono::steady_clock::now();
}

bool JobStore::cancel(const std::string &id) {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) {
        return false;
    }
    if (it->second.status == "queued" || it->second.status == "running") {
        it->second.status = "cancelled";
        it->second.finished = std::chrono::steady_clock::now();
    } else {
        erase_locked(it);
    }
    return true;
}

std::optional<JobRecord> JobStore::get(const std::string &id, bool with_result) {
    std::lock_guard lock(mutex_);
    expire_locked();
    auto it = jobs_.find(id);
    if (it == jobs_.end()) {
        return std::nullopt;
    }
    // Copy the small fields; the result is shared (a reference count), or left out.
    const JobRecord &r = it->second;
    JobRecord out;
    out.id = r.id;
    out.status = r.status;
    out.error = r.error;
    out.finished = r.finished;
    out.notes = r.notes;
    if (with_result) {
        out.result = r.result;
    }
    return out;
}

int JobStore::size() {
    std::lock_guard lock(mutex_);
    return int(jobs_.size());
}

std::size_t JobStore::result_bytes() {
    std::lock_guard lock(mutex_);
    return bytes_;
}

JobStore::Jobs::iterator JobStore::erase_locked(Jobs::iterator it) {
    if (it->second.result) {
        bytes_ -= it->second.result->size();
    }
    return jobs_.erase(it);
}

JobStore::Jobs::iterator JobStore::oldest_finished_locked(bool with_result) {
    auto oldest = jobs_.end();
    for (auto it = jobs_.begin(); it != jobs_.end(); ++it) {
        if (is_finished(it->second) && (!with_result || it->second.result) &&
            (oldest == jobs_.end() || it->second.finished < oldest->second.finished)) {
            oldest = it;
        }
    }
    return oldest;
}

void JobStore::expire_locked() {
    const auto now = std::chrono::steady_clock::now();
    for (auto it = jobs_.begin(); it != jobs_.end();) {
        if (is_finished(it->second) && now - it->second.finished > keep_) {
            it = erase_locked(it);
        } else {
            ++it;
        }
    }
    // Over the count bound: drop the oldest finished jobs first.
    while (jobs_.size() > max_jobs_) {
        auto oldest = oldest_finished_locked(false);
        if (oldest == jobs_.end()) {
            break;
        }
        erase_locked(oldest);
    }
}

InProcessJobs::InProcessJobs(const Config &config, RenderPool &pool, Renderer render)
    : pool_(pool), render_(std::move(render)),
      store_(std::chrono::seconds(config.job_keep_seconds), std::size_t(config.max_jobs),
             config.max_job_bytes) {}

Result<JobClaim, HttpError> InProcessJobs::submit(JobInput job, const std::string &key,
                                                  const std::string &fingerprint) {
    const JobClaim claim = key.empty() ? JobClaim{JobClaim::Outcome::created, store_.create()}
                                       : store_.create(key, fingerprint);
    if (claim.outcome != JobClaim::Outcome::created) {
        return claim;
    }
    const RenderPool::Submit result = queue(claim.id, std::move(job));
    if (result == RenderPool::Submit::accepted) {
        return claim;
    }
    if (!key.empty()) {
        store_.forget_key(key);
    }
    store_.cancel(claim.id); // cancels the queued job
    store_.cancel(claim.id); // and deletes it
    return result == RenderPool::Submit::queue_full
               ? HttpError(ServerCode::queue_full, "the queue is full; retry later")
               : HttpError(ServerCode::not_ready, "dot3d cannot take jobs now");
}

RenderPool::Submit InProcessJobs::queue(const std::string &id, JobInput job) {
    auto shared_job = std::make_shared<JobInput>(std::move(job));
    return pool_.submit(
        [this, id, shared_job](RenderContext *context) {
            if (!store_.start(id)) {
                return; // cancelled while queued
            }
            if (context == nullptr) {
                store_.fail(id, {ErrorCode::render_deadline,
                                 "the job waited past its deadline (or dot3d is shutting down)"});
                return;
            }
            JobOutcome png = render_(*shared_job, *context);
            if (png) {
                store_.finish(id, std::move(png->bytes), std::move(png->notes));
            } else {
                store_.fail(id, png.error());
            }
        },
        std::chrono::steady_clock::time_point::max(),
        [this, id](const std::string &what) {
            store_.fail(id, {ErrorCode::internal, what});
        });
}

Result<std::optional<JobRecord>, HttpError> InProcessJobs::get(const std::string &id,
                                                               bool with_result) {
    return store_.get(id, with_result);
}

Result<bool, HttpError> InProcessJobs::cancel(const std::string &id) {
    return store_.cancel(id);
}

} // namespace dot3::server
