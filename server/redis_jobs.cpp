#include "redis_jobs.hpp"

#include "notes.hpp"
#include "random_id.hpp"

#include <chrono>
#include <cstring>
#include <unistd.h>
#include <utility>

namespace dot3::server {

namespace {

using Clock = std::chrono::steady_clock;
const std::string kStream = "dot3:jobs";
const std::string kGroup = "dot3d";
std::string job_key(const std::string &id) {
    return "dot3:job:" + id;
}
std::string input_key(const std::string &id) {
    return "dot3:input:" + id;
}
std::string result_key(const std::string &id) {
    return "dot3:result:" + id;
}

// Waiting jobs and their inputs live this long at least (a queue nobody reads for a day).
constexpr long long kPendingTtl = 86400;

// Queues a job atomically: its hash, its input, its stream entry. With an idempotency key, the job
// already named by it (while its hash lives) instead: "replayed:ID" when it was submitted with the
// same request fingerprint, "conflict:" when with another. The key's value is "ID FINGERPRINT".
// KEYS: job, input, stream, key. ARGV: id, input bytes, ttl, created, has key, fingerprint.
const char *const kSubmit = R"(
if ARGV[5] == '1' then
  local existing = redis.call('GET', KEYS[4])
  if existing then
    local space = string.find(existing, ' ', 1, true)
    local id = space and string.sub(existing, 1, space - 1) or existing
    if redis.call('EXISTS', 'dot3:job:' .. id) == 1 then
      if space and string.sub(existing, space + 1) == ARGV[6] then return 'replayed:' .. id end
      return 'conflict:'
    end
  end
  redis.call('SET', KEYS[4], ARGV[1] .. ' ' .. ARGV[6], 'EX', ARGV[3])
end
redis.call('HSET', KEYS[1], 'status', 'queued', 'attempts', 0, 'completions', 0, 'created', ARGV[4])
redis.call('EXPIRE', KEYS[1], ARGV[3])
redis.call('SET', KEYS[2], ARGV[2], 'EX', ARGV[3])
redis.call('XADD', KEYS[3], '*', 'id', ARGV[1])
return 'new:' .. ARGV[1]
)";

// The first finish of a job wins; later ones (a replica that was thought dead) change nothing.
// KEYS: job, result, input, stream. ARGV: status, png, keep, error status, code, message, replica,
// stream message id, group, notes (a JSON array).
const char *const kFinish = R"(
local s = redis.call('HGET', KEYS[1], 'status')
redis.call('XACK', KEYS[4], ARGV[9], ARGV[8])
redis.call('XDEL', KEYS[4], ARGV[8])
if s == false or s == 'done' or s == 'failed' or s == 'cancelled' then return 0 end
if ARGV[1] == 'done' then redis.call('SET', KEYS[2], ARGV[2], 'EX', ARGV[3]) end
redis.call('HSET', KEYS[1], 'status', ARGV[1], 'error_status', ARGV[4], 'error_code', ARGV[5],
           'error_message', ARGV[6], 'replica', ARGV[7], 'notes', ARGV[10])
redis.call('HINCRBY', KEYS[1], 'completions', 1)
redis.call('EXPIRE', KEYS[1], ARGV[3])
redis.call('DEL', KEYS[3])
return 1
)";

// Cancels: a queued or running job becomes cancelled (its input dropped); a finished one is
// deleted. KEYS: job, input, result. ARGV: keep. Returns 0 when unknown.
const char *const kCancel = R"(
local s = redis.call('HGET', KEYS[1], 'status')
if s == false then return 0 end
if s == 'queued' or s == 'running' then
  redis.call('HSET', KEYS[1], 'status', 'cancelled')
  redis.call('EXPIRE', KEYS[1], ARGV[1])
  redis.call('DEL', KEYS[2])
else
  redis.call('DEL', KEYS[1], KEYS[2], KEYS[3])
end
return 1
)";

void put_u64(std::string &out, std::uint64_t v) {
    for (int i = 0; i < 8; ++i)
        out.push_back(char((v >> (8 * i)) & 0xff));
}
void put_bytes(std::string &out, std::string_view s) {
    put_u64(out, s.size());
    out.append(s);
}

struct Reader {
    std::string_view in;
    bool ok = true;
    std::uint64_t u64() {
        if (in.size() < 8) {
            ok = false;
            return 0;
        }
        std::uint64_t v = 0;
        for (int i = 0; i < 8; ++i)
            v |= std::uint64_t(std::uint8_t(in[std::size_t(i)])) << (8 * i);
        in.remove_prefix(8);
        return v;
    }
    std::string bytes() {
        const std::uint64_t n = u64();
        if (!ok || n > in.size()) {
            ok = false;
            return {};
        }
        std::string s(in.substr(0, n));
        in.remove_prefix(n);
        return s;
    }
};

std::string now_seconds() {
    return std::to_string(std::chrono::duration_cast<std::chrono::seconds>(
                              std::chrono::system_clock::now().time_since_epoch())
                              .count());
}

// Field -> value of an XREADGROUP entry's field list.
std::string field(const RedisReply &r, std::string_view name) {
    for (std::size_t i = 0; i + 1 < r.elements.size(); i += 2) {
        if (r.elements[i].str == name)
            return r.elements[i + 1].str;
    }
    return {};
}

// The (message id, job id) entries of a stream reply's message list.
std::vector<std::pair<std::string, std::string>> messages(const RedisReply &list) {
    std::vector<std::pair<std::string, std::string>> out;
    for (const auto &m : list.elements) {
        if (m.type != RedisReply::Type::array || m.elements.size() < 2)
            continue;
        out.emplace_back(m.elements[0].str, field(m.elements[1], "id"));
    }
    return out;
}

// How the job routes answer a failed request to Redis: 503 jobs_unavailable with its message.
HttpError unavailable(std::string message) {
    return {ServerCode::jobs_unavailable, std::move(message)};
}

} // namespace

std::string encode_job(const JobInput &job) {
    std::string out = "D3J1";
    out.push_back(char(job.kind));
    put_bytes(out,
              std::string_view(reinterpret_cast<const char *>(job.body.data()), job.body.size()));
    out.push_back(job.scene ? 1 : 0);
    put_bytes(out, job.scene ? *job.scene : std::string());
    put_u64(out, job.files.size());
    for (const auto &[name, bytes] : job.files) {
        put_bytes(out, name);
        put_bytes(out,
                  std::string_view(reinterpret_cast<const char *>(bytes.data()), bytes.size()));
    }
    put_u64(out, job.params.size());
    for (const auto &[k, v] : job.params) {
        put_bytes(out, k);
        put_bytes(out, v);
    }
    // Last, so a job written before environments existed still reads.
    put_bytes(out, std::string_view(reinterpret_cast<const char *>(job.environment.data()),
                                    job.environment.size()));
    return out;
}

std::optional<JobInput> decode_job(std::string_view bytes) {
    if (bytes.size() < 6 || bytes.substr(0, 4) != "D3J1")
        return std::nullopt;
    JobInput job;
    const int kind = static_cast<unsigned char>(bytes[4]);
    if (kind < 0 || kind > int(JobInput::Kind::gltf_json))
        return std::nullopt;
    job.kind = JobInput::Kind(kind);
    Reader r{bytes.substr(5)};
    const std::string body = r.bytes();
    job.body.assign(body.begin(), body.end());
    if (r.in.empty())
        return std::nullopt;
    const bool has_scene = r.in[0] != 0;
    r.in.remove_prefix(1);
    std::string scene = r.bytes();
    if (has_scene)
        job.scene = std::move(scene);
    for (std::uint64_t n = r.u64(), i = 0; r.ok && i < n; ++i) {
        std::string name = r.bytes(), file = r.bytes();
        job.files.emplace(std::move(name), std::vector<std::uint8_t>(file.begin(), file.end()));
    }
    for (std::uint64_t n = r.u64(), i = 0; r.ok && i < n; ++i) {
        std::string k = r.bytes(), v = r.bytes();
        job.params.emplace(std::move(k), std::move(v));
    }
    if (r.ok && !r.in.empty()) {
        const std::string environment = r.bytes();
        job.environment.assign(environment.begin(), environment.end());
    }
    if (!r.ok)
        return std::nullopt;
    return job;
}

RedisJobs::RedisJobs(const Config &config, RenderPool &pool, Renderer render)
    : config_(config), pool_(pool), render_(std::move(render)) {
    address_ = parse_redis_url(config.jobs_redis).value();
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    consumer_ = !config.replica.empty()
                    ? config.replica
                    : std::string(host) + ":" + std::to_string(getpid()) + ":" + random_hex(4);
    requests_ = std::make_unique<RedisConnection>(address_, std::chrono::milliseconds(2000));
    reason_ = "Redis not contacted yet";
    consumer_thread_ = std::thread([this] { consume(); });
}

RedisJobs::~RedisJobs() {
    stop_ = true;
    if (consumer_thread_.joinable())
        consumer_thread_.join();
}

void RedisJobs::stop_taking() {
    stop_ = true;
}

std::optional<std::string> RedisJobs::unreachable() const {
    if (healthy_.load()) {
        return std::nullopt;
    }
    std::lock_guard lock(mutex_);
    return reason_;
}

void RedisJobs::set_unhealthy(const std::string &why) {
    healthy_ = false;
    std::lock_guard lock(mutex_);
    reason_ = why;
}

Result<RedisReply> RedisJobs::request(const std::vector<std::string> &args) {
    // While the consumer thread (which pings every half second) finds Redis unreachable, answer
    // at once instead of holding an I/O thread through connection timeouts.
    if (auto why = unreachable()) {
        return Error{ErrorCode::io_failed, *why};
    }
    std::lock_guard lock(mutex_);
    auto r = requests_->command(args);
    if (!r) {
        // A connection from before a Redis restart fails once: reconnect and try again.
        r = requests_->command(args);
    }
    if (!r) {
        healthy_ = false;
        reason_ = r.error().message;
    }
    return r;
}

Result<JobClaim, HttpError> RedisJobs::submit(JobInput job, const std::string &idempotency_key,
                                              const std::string &fingerprint) {
    const std::string id = random_hex(kJobIdBytes);
    auto r = request({"EVAL", kSubmit, "4", job_key(id), input_key(id), kStream,
                      "dot3:idem:" + idempotency_key, id, encode_job(job),
                      std::to_string(std::max<long long>(kPendingTtl, config_.job_keep_seconds)),
                      now_seconds(), idempotency_key.empty() ? "0" : "1", fingerprint});
    if (!r)
        return unavailable(r.error().message);
    if (r->is_error())
        return unavailable("Redis refused the job: " + r->str);
    const std::string kind = r->str.substr(0, r->str.find(':'));
    const std::string named = r->str.substr(r->str.find(':') + 1);
    if (kind == "conflict")
        return JobClaim{JobClaim::Outcome::conflict, ""};
    return JobClaim{kind == "replayed" ? JobClaim::Outcome::replayed : JobClaim::Outcome::created,
                    named};
}

Result<std::optional<JobRecord>, HttpError> RedisJobs::get(const std::string &id,
                                                           bool with_result) {
    if (id.size() != 2 * kJobIdBytes ||
        id.find_first_not_of("0123456789abcdef") != std::string::npos) {
        return std::optional<JobRecord>{};
    }
    // Only the fields a status needs; the result is its own key, read only for /result.
    static const char *const kFields[] = {"status",       "error_code", "error_message",
                                          "error_status", "attempts",   "completions",
                                          "replica",      "notes"};
    std::vector<std::string> args = {"HMGET", job_key(id)};
    args.insert(args.end(), std::begin(kFields), std::end(kFields));
    auto r = request(args);
    if (!r)
        return unavailable(r.error().message);
    if (r->type != RedisReply::Type::array || r->elements.size() != std::size(kFields) ||
        r->elements[0].is_nil()) {
        return std::optional<JobRecord>{};
    }
    const auto value = [&](std::size_t i) { return r->elements[i].str; };
    JobRecord rec;
    rec.id = id;
    rec.status = value(0);
    // A failure as the replica that rendered the job recorded it (its status, code and message).
    rec.error.code = value(1);
    rec.error.message = value(2);
    rec.error.status = http::status(std::atoi(value(3).c_str()));
    rec.deliveries =
        JobRecord::Deliveries{std::atoi(value(4).c_str()), std::atoi(value(5).c_str()), value(6)};
    rec.notes = notes_from_json(value(7));
    if (with_result && rec.status == "done") {
        auto png = request({"GET", result_key(id)});
        if (!png)
            return unavailable(png.error().message);
        if (png->is_nil())
            return std::optional<JobRecord>{}; // expired between the two reads
        rec.result = std::make_shared<const std::string>(std::move(png->str));
    }
    return std::optional<JobRecord>(std::move(rec));
}

Result<bool, HttpError> RedisJobs::cancel(const std::string &id) {
    if (id.size() != 2 * kJobIdBytes ||
        id.find_first_not_of("0123456789abcdef") != std::string::npos)
        return false;
    auto r = request({"EVAL", kCancel, "3", job_key(id), input_key(id), result_key(id),
                      std::to_string(config_.job_keep_seconds)});
    if (!r)
        return unavailable(r.error().message);
    return r->type == RedisReply::Type::integer && r->integer == 1;
}

// Takes one message: counts the delivery, skips what is finished or cancelled, fails what has
// been delivered too often (a job that keeps killing its replica), and hands the rest to the
// render pool.
void RedisJobs::take(RedisConnection &c, const std::string &message, const std::string &id) {
    const auto ack = [&] {
        c.command({"XACK", kStream, kGroup, message});
        c.command({"XDEL", kStream, message});
    };
    auto attempts = c.command({"HINCRBY", job_key(id), "attempts", "1"});
    auto status = c.command({"HGET", job_key(id), "status"});
    if (!attempts || !status)
        return; // Redis went away: the message stays pending
    const std::string s = status->str;
    if (status->is_nil() || s == "done" || s == "failed" || s == "cancelled") {
        if (status->is_nil())
            c.command({"DEL", job_key(id)}); // HINCRBY made an orphan hash
        ack();
        return;
    }
    if (attempts->integer > config_.jobs_max_attempts) {
        finish(id, message,
               HttpError(ServerCode::job_abandoned,
                         "the job was taken " + std::to_string(attempts->integer - 1) +
                             " times by replicas that stopped before finishing it"));
        return;
    }
    auto input = c.command({"GET", input_key(id)});
    if (!input)
        return;
    std::optional<JobInput> job = input->is_nil() ? std::nullopt : decode_job(input->str);
    if (!job) {
        finish(id, message,
               HttpError(ServerCode::job_lost, "the job's input expired or is unreadable"));
        return;
    }
    c.command({"HSET", job_key(id), "status", "running", "replica", consumer_});
    {
        std::lock_guard lock(mutex_);
        taken_.insert(message);
    }
    ++working_;
    auto shared = std::make_shared<JobInput>(std::move(*job));
    const auto submitted = pool_.submit(
        [this, id, message, shared](RenderContext *context) {
            if (context != nullptr) {
                finish(id, message, render_(*shared, *context));
            } // no context: shutting down; the message stays pending for another replica
            {
                std::lock_guard lock(mutex_);
                taken_.erase(message);
            }
            --working_;
        },
        Clock::time_point::max(),
        [this, id, message](const std::string &what) {
            {
                std::lock_guard lock(mutex_);
                taken_.erase(message);
            }
            --working_;
            finish(id, message, JobOutcome(HttpError(ErrorCode::internal, what)));
        });
    if (submitted != RenderPool::Submit::accepted) {
        std::lock_guard lock(mutex_);
        taken_.erase(message);
        --working_;
    }
}

void RedisJobs::finish(const std::string &id, const std::string &message, const JobOutcome &o) {
    RedisConnection c(address_, std::chrono::milliseconds(2000));
    const bool done = o.ok();
    auto r = c.command({"EVAL", kFinish, "4", job_key(id), result_key(id), input_key(id), kStream,
                        done ? "done" : "failed", done ? o.value().bytes : "",
                        std::to_string(config_.job_keep_seconds),
                        done ? "0" : std::to_string(unsigned(o.error().status)),
                        done ? "" : o.error().code, done ? "" : o.error().message, consumer_,
                        message, kGroup, done ? notes_json(o.value().notes) : "[]"});
    if (r && r->type == RedisReply::Type::integer && r->integer == 1 && done) {
        ++rendered_;
    }
    // Redis unreachable: the message stays pending and another replica renders it again (the
    // same bytes) after the visibility timeout.
}

void RedisJobs::consume() {
    RedisConnection c(address_, std::chrono::milliseconds(2000));
    const auto visibility = std::chrono::seconds(config_.jobs_visibility_seconds);
    const std::string visibility_ms = std::to_string(config_.jobs_visibility_seconds * 1000);
    auto next_claim = Clock::now(), next_refresh = Clock::now();
    bool group_ready = false;
    while (!stop_) {
        auto ping = c.command({"PING"});
        if (!ping || ping->is_error()) {
            set_unhealthy(ping ? "Redis: " + ping->str : ping.error().message);
            group_ready = false;
            std::this_thread::sleep_for(std::chrono::milliseconds(250));
            continue;
        }
        if (!group_ready) {
            // The group survives in Redis; a restarted Redis without persistence needs it again.
            auto g = c.command({"XGROUP", "CREATE", kStream, kGroup, "0", "MKSTREAM"});
            if (!g)
                continue;
            group_ready = !g->is_error() || g->str.find("BUSYGROUP") != std::string::npos;
            if (!group_ready) {
                set_unhealthy("Redis: " + g->str);
                continue;
            }
        }
        healthy_ = true;
        const auto now = Clock::now();
        // Keep what this replica renders claimed: XCLAIM with min-idle 0 resets the idle time.
        if (now >= next_refresh) {
            std::vector<std::string> args = {"XCLAIM", kStream, kGroup, consumer_, "0"};
            {
                std::lock_guard lock(mutex_);
                args.insert(args.end(), taken_.begin(), taken_.end());
            }
            if (args.size() > 5) {
                args.push_back("JUSTID");
                c.command(args);
            }
            next_refresh = now + visibility / 3;
        }
        // Take no more than the workers can start now, so that work spreads over the replicas.
        if (working_.load() >= config_.workers) {
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
            continue;
        }
        // Jobs of replicas that stopped refreshing them (they died): take them over.
        if (now >= next_claim) {
            next_claim = now + std::min<Clock::duration>(visibility / 2, std::chrono::seconds(5));
            auto r = c.command(
                {"XAUTOCLAIM", kStream, kGroup, consumer_, visibility_ms, "0-0", "COUNT", "1"});
            if (r && r->type == RedisReply::Type::array && r->elements.size() >= 2) {
                const auto list = messages(r->elements[1]);
                for (const auto &[message, id] : list) {
                    take(c, message, id);
                }
                if (!list.empty()) {
                    next_claim = now; // there may be more
                    continue;
                }
            }
        }
        auto r = c.command({"XREADGROUP", "GROUP", kGroup, consumer_, "COUNT", "1", "BLOCK", "500",
                            "STREAMS", kStream, ">"},
                           std::chrono::milliseconds(3000));
        if (!r)
            continue;
        if (r->is_error()) {
            if (r->str.find("NOGROUP") != std::string::npos)
                group_ready = false;
            continue;
        }
        for (const auto &stream : r->elements) {
            if (stream.elements.size() < 2)
                continue;
            for (const auto &[message, id] : messages(stream.elements[1])) {
                take(c, message, id);
            }
        }
    }
}

} // namespace dot3::server
