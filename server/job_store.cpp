#include "job_store.hpp"

#include "random_id.hpp"

namespace dot3::server {

std::string JobStore::create() {
    const std::string id = random_hex(kJobIdBytes);
    std::lock_guard lock(mutex_);
    expire_locked();
    JobRecord r;
    r.id = id;
    jobs_[r.id] = r;
    return r.id;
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

void JobStore::finish(const std::string &id, std::string png) {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second.status == "cancelled") {
        return;
    }
    it->second.status = "done";
    it->second.result = std::move(png);
    it->second.finished = std::chrono::steady_clock::now();
}

void JobStore::fail(const std::string &id, int status, std::string code, std::string message) {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second.status == "cancelled") {
        return;
    }
    it->second.status = "failed";
    it->second.error_status = status;
    it->second.error_code = std::move(code);
    it->second.error_message = std::move(message);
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
        jobs_.erase(it);
    }
    return true;
}

std::optional<JobRecord> JobStore::get(const std::string &id) {
    std::lock_guard lock(mutex_);
    expire_locked();
    auto it = jobs_.find(id);
    if (it == jobs_.end()) {
        return std::nullopt;
    }
    return it->second;
}

int JobStore::size() {
    std::lock_guard lock(mutex_);
    return int(jobs_.size());
}

void JobStore::expire_locked() {
    const auto now = std::chrono::steady_clock::now();
    for (auto it = jobs_.begin(); it != jobs_.end();) {
        const bool finished = it->second.status != "queued" && it->second.status != "running";
        if (finished && now - it->second.finished > keep_) {
            it = jobs_.erase(it);
        } else {
            ++it;
        }
    }
    // Over the count bound: drop the oldest finished jobs first.
    while (jobs_.size() > max_jobs_) {
        auto oldest = jobs_.end();
        for (auto it = jobs_.begin(); it != jobs_.end(); ++it) {
            const bool finished = it->second.status != "queued" && it->second.status != "running";
            if (finished && (oldest == jobs_.end() || it->second.finished < oldest->second.finished)) {
                oldest = it;
            }
        }
        if (oldest == jobs_.end()) {
            break;
        }
        jobs_.erase(oldest);
    }
}

} // namespace dot3::server
