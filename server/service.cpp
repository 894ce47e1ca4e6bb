#include "service.hpp"

#include "body.hpp"
#include "job_store.hpp"
#include "notes.hpp"
#include "random_id.hpp"
#include "request_checks.hpp"
#include "samples.hpp"
#include "sha256.hpp"
#include "web_assets.hpp"

#include "dot3/lint.hpp"
#include "dot3/parameters.hpp"
#include "dot3/sheet.hpp"
#include "dot3/tangents.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <string_view>

namespace dot3::server {

namespace {

using Clock = std::chrono::steady_clock;

// GET /v1/assets/{id}/render: the same URL is the same image for as long as dot3's version is.
constexpr const char *kImmutable = "public, max-age=31536000, immutable";

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// Invalid UTF-8 (a failed job's message may quote the input) becomes U+FFFD, as in error bodies.
Response json_response(unsigned version, bool keep_alive, http::status status,
                       const nlohmann::json &body) {
    Response res{status, version};
    res.set(http::field::content_type, "application/json");
    res.set(http::field::cache_control, "no-store");
    res.body() = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    res.keep_alive(keep_alive);
    res.prepare_payload();
    return res;
}

// A 200 with a body of the given type.
Response body_response(unsigned version, bool keep_alive, const char *content_type,
                       std::string body) {
    Response res{http::status::ok, version};
    res.set(http::field::content_type, content_type);
    res.body() = std::move(body);
    res.keep_alive(keep_alive);
    res.prepare_payload();
    return res;
}

// The 200 of a route's work (run()); with its ETag unless `etag` is empty.
void set_notes(Response &res, const std::vector<std::string> &notes) {
    if (!notes.empty()) {
        res.set(boost::beast::string_view(kNotesHeader.data(), kNotesHeader.size()),
                notes_json(notes));
    }
}

Response artifact_response(Artifact artifact, const std::string &etag, unsigned version,
                           bool keep_alive) {
    Response res{http::status::ok, version};
    res.keep_alive(keep_alive);
    res.set(http::field::content_type, artifact.content_type);
    if (std::string_view(artifact.content_type).starts_with("image/")) {
        res.set(http::field::vary, "Accept"); // the format follows Accept (negotiate)
    }
    res.body() = std::move(artifact.bytes);
    set_notes(res, artifact.notes);
    if (!etag.empty()) {
        res.set(http::field::etag, etag);
    }
    res.prepare_payload();
    return res;
}

std::string_view query_of(const Request &r) {
    std::string_view target(r.target().data(), r.target().size());
    const auto q = target.find('?');
    return q == std::string_view::npos ? std::string_view() : target.substr(q + 1);
}

// 64 bits: a request id names a log line, it grants nothing.
std::string make_request_id() {
    return random_hex(8);
}

// An Idempotency-Key names a job only for the client that sent it: keys live in a namespace per
// Authorization header (hashed, so the stores never hold a token), "public" without one. With
// dot3d's single token that is one namespace; behind a proxy that authenticates per user with
// its own Authorization header, it is one per user.
std::string idempotency_scope(const Request &request) {
    auto it = request.find(http::field::authorization);
    if (it == request.end()) {
        return "public";
    }
    return sha256_hex("dot3 idempotency scope\n" + std::string(it->value())).substr(0, 32);
}

// What decides a job's result, hashed: method, path, query (as sent), Content-Type, body and
// Accept (where sent), each length-prefixed so that no two requests share an encoding. The same key
// with another fingerprint is a different request (422 idempotency_conflict).
std::string request_fingerprint(const Request &request) {
    Sha256 h;
    const auto field = [&](std::string_view s) {
        std::string length(8, '\0');
        for (int i = 0; i < 8; ++i) {
            length[std::size_t(i)] = char((std::uint64_t(s.size()) >> (8 * i)) & 0xff);
        }
        h.update(length);
        h.update(s);
    };
    field(std::string_view(request.method_string().data(), request.method_string().size()));
    field(path_of(request));
    field(query_of(request));
    auto type = request.find(http::field::content_type);
    field(type == request.end() ? std::string_view()
                                : std::string_view(type->value().data(), type->value().size()));
    field(request.body());
    // Accept chooses a render's format (negotiate): another Accept is another result.
    if (auto accept = request.find(http::field::accept); accept != request.end()) {
        field("Accept");
        field(std::string_view(accept->value().data(), accept->value().size()));
    }
    return h.hex_digest();
}

// Stored assets are scoped as Idempotency-Keys are: an id names an asset only for the
// Authorization header that uploaded it ("public" without one). Ids are content hashes, which
// anyone holding the file can compute, so the scope is what keeps one client's uploads from
// another.
std::string asset_scope(const Request &request) {
    auto it = request.find(http::field::authorization);
    if (it == request.end()) {
        return "public";
    }
    return sha256_hex("dot3 asset scope\n" + std::string(it->value())).substr(0, 32);
}

HttpError asset_unknown(std::string_view id) {
    return {ServerCode::asset_unknown,
            "no stored asset '" + std::string(id) +
                "' here (never uploaded, deleted, evicted, or stored on another replica): upload "
                "it again (POST /v1/assets) and retry"};
}

// The ETag of GET /v1/assets/{id}/render: the id, dot3's version and the parameters, numbers
// written one way (yaw=30 and yaw=30.0 are one image), so that one render is one URL's one tag.
std::string asset_render_etag(std::string_view id,
                              const std::map<std::string, std::string, std::less<>> &params) {
    std::string text = "dot3 " DOT3_VERSION "\n" + std::string(id) + "\n";
    for (const auto &[name, value] : params) {
        std::string normal = value;
        const Parameter *p = find_parameter(name);
        if (p != nullptr &&
            (p->type == ParameterType::integer || p->type == ParameterType::number)) {
            double v = 0;
            const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
            char buf[32];
            if (ec == std::errc() && end == value.data() + value.size()) {
                const auto out = std::to_chars(buf, buf + sizeof buf, v);
                normal.assign(buf, out.ptr);
            }
        }
        text += name + "=" + normal + "\n";
    }
    return "\"" + sha256_hex(text).substr(0, 32) + "\"";
}

// A hash of everything that decides a response: route, body, parts, parameters (and the stored
// asset's id when the model is one).
std::string etag_of(std::string_view route, const JobInput &job, std::string_view asset = {}) {
    std::uint64_t h = job_hash(job);
    const auto mix = [&](std::string_view s) {
        for (unsigned char c : s) {
            h = (h ^ c) * 1099511628211ull;
        }
        h = (h ^ 0xff) * 1099511628211ull; // separator
    };
    mix(route);
    mix(asset);
    mix(std::string_view(reinterpret_cast<const char *>(job.environment.data()),
                         job.environment.size()));
    for (const auto &[k, v] : job.params) {
        mix(k);
        mix(v);
    }
    char out[24];
    std::snprintf(out, sizeof out, "\"%016llx\"", static_cast<unsigned long long>(h));
    return out;
}

std::string timestamp() {
    const auto now = std::chrono::system_clock::now();
    const std::time_t t = std::chrono::system_clock::to_time_t(now);
    const auto ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() %
        1000;
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[96];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                  tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, int(ms));
    return buf;
}

// The request id: the client's X-Request-Id (up to 128 bytes), or a new one.
std::string request_id_of(const RequestHeader &header) {
    if (auto it = header.find("X-Request-Id");
        it != header.end() && !it->value().empty() && it->value().size() <= 128) {
        return std::string(it->value());
    }
    return make_request_id();
}

// The body of GET /v1/jobs/{id}: its status, how it failed, where its result is, and the
// deliveries the store counts (the Redis store's).
nlohmann::json job_status(const JobRecord &job, const std::string &id) {
    nlohmann::json body = {{"id", id}, {"status", job.status}};
    if (job.deliveries) {
        body["attempts"] = job.deliveries->attempts;
        body["completions"] = job.deliveries->completions;
        if (!job.deliveries->replica.empty())
            body["replica"] = job.deliveries->replica;
    }
    if (job.status == "failed") {
        body["error"] = {{"code", job.error.code},
                         {"message", job.error.message},
                         {"status", unsigned(job.error.status)}};
    }
    if (job.status == "done") {
        body["result"] = "/v1/jobs/" + id + "/result";
        body["notes"] = job.notes;
    }
    return body;
}

// The Accept header of a render (dot3/encode.hpp, negotiate_format): where the query names no
// format and Accept names one exactly, that format, as if the query had named it; an Accept that
// allows none of the formats is 406, unless the query names one (an explicit format wins).
Result<Ok, HttpError> negotiate(const Request &request,
                                std::map<std::string, std::string, std::less<>> &params) {
    auto it = request.find(http::field::accept);
    if (it == request.end() || params.count("format")) {
        return Ok{};
    }
    const std::string_view accept(it->value().data(), it->value().size());
    const AcceptChoice choice = negotiate_format(accept);
    if (!choice.acceptable) {
        return HttpError{ServerCode::not_acceptable,
                         "Accept '" + std::string(accept) +
                             "' allows none of image/png, image/jpeg, image/webp; send one of "
                             "them or */*, or name the format (format=png|jpeg|webp)"};
    }
    if (choice.format) {
        params["format"] = std::string(kImageFormatNames[std::size_t(*choice.format)]);
    }
    return Ok{};
}

} // namespace

Service::Service(const Config &config)
    : config_(config), pool_(config.workers, config.queue, ContextOptions::from_environment()),
      scenes_(32, std::size_t(config.scene_cache_mb) << 20),
      assets_({std::size_t(config.asset_store_mb) << 20, std::size_t(config.asset_store_entries),
               config.asset_store_dir}),
      jobs_(make_async_jobs(config, pool_, [this](const JobInput &job, RenderContext &context) {
          return render_job(job, context);
      })) {}

Response Service::readyz(const Request &request) {
    if (shutting_down()) {
        return error_response({ServerCode::shutting_down, "dot3d is shutting down"},
                              request.version(), request.keep_alive());
    }
    if (!pool_.ready()) {
        return error_response({ServerCode::not_ready, pool_.not_ready_reason()}, request.version(),
                              request.keep_alive());
    }
    if (auto why = jobs_->unreachable()) {
        return error_response({ServerCode::not_ready, "the job store is unreachable: " + *why},
                              request.version(), request.keep_alive());
    }
    return json_response(request.version(), request.keep_alive(), http::status::ok,
                         {{"status", "ready"}, {"renderer", pool_.renderer()}});
}

// Every answer goes out through here: request id, metrics and one JSON log line.
void Service::record(Response &res, const std::string &request_id, const std::string &method,
                     const std::string &path, Clock::time_point start) {
    res.set("X-Request-Id", request_id);
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    metrics_.request(route_label(path), res.result_int(), seconds);
    nlohmann::json line = {{"ts", timestamp()},          {"request_id", request_id},
                           {"method", method},           {"path", path},
                           {"status", res.result_int()}, {"duration_ms", seconds * 1000},
                           {"bytes", res.body().size()}};
    std::cerr << line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n"
              << std::flush;
}

Response Service::answer_early(const RequestHeader *header, Response res, Clock::time_point start) {
    static const RequestHeader kNothing;
    const RequestHeader &h = header != nullptr ? *header : kNothing;
    record(res, request_id_of(h), header != nullptr ? std::string(h.method_string()) : "",
           std::string(path_of(h)), start);
    return res;
}

void Service::handle(const Request &request, Responder respond) {
    const auto start = Clock::now();
    const std::string request_id = request_id_of(request);
    const std::string method(request.method_string());
    const std::string path(path_of(request));
    Responder finish = [this, respond = std::move(respond), start, request_id, method,
                        path](Response res) {
        record(res, request_id, method, path, start);
        respond(std::move(res));
    };
    route(request, finish);
}

// One request being routed: what every route reads of it, and the two answers all routes give.
struct Service::Exchange {
    const Request &request;
    Responder &respond;
    std::string_view path;
    unsigned version;
    bool keep_alive;
    http::verb method;

    void error(const HttpError &e) const { respond(error_response(e, version, keep_alive)); }
    // Whether the method is `verb` (HEAD counting as GET); answers 405 when not.
    bool need(http::verb verb) const {
        if (method == verb || (verb == http::verb::get && method == http::verb::head)) {
            return true;
        }
        respond(method_not_allowed(verb, path, version, keep_alive));
        return false;
    }
};

void Service::route(const Request &request, Responder &respond) {
    const Exchange x{
        request,         respond, path_of(request), request.version(), request.keep_alive(),
        request.method()};
    if (route_public(x)) {
        return;
    }
    if (x.path.rfind("/v1/", 0) != 0) {
        x.error({ServerCode::not_found, "no such endpoint: " + std::string(x.path)});
        return;
    }
    if (!bearer_authorized(request, config_.token)) {
        respond(unauthorized(x.version, x.keep_alive));
        return;
    }
    if (x.path == "/v1/samples" || x.path.rfind("/v1/samples/", 0) == 0) {
        serve_samples(x);
        return;
    }
    if (x.path.rfind("/v1/jobs/", 0) == 0) {
        serve_job(x);
        return;
    }
    if (x.path == "/v1/assets" || x.path.rfind("/v1/assets/", 0) == 0) {
        serve_assets(x);
        return;
    }
    serve_work(x);
}

bool Service::route_public(const Exchange &x) {
    if (x.path == "/healthz") {
        if (x.need(http::verb::get)) {
            x.respond(json_response(x.version, x.keep_alive, http::status::ok, {{"status", "ok"}}));
        }
        return true;
    }
    if (x.path == "/readyz") {
        if (x.need(http::verb::get)) {
            x.respond(readyz(x.request));
        }
        return true;
    }
    if (x.path == "/metrics") {
        if (x.need(http::verb::get)) {
            const JobCounts jobs = jobs_->counts();
            x.respond(body_response(
                x.version, x.keep_alive, "text/plain; version=0.0.4",
                metrics_.text(pool_.queued(), pool_.in_flight(), jobs.stored, jobs.rendered)));
        }
        return true;
    }
    if (x.path == "/openapi.json") {
        if (x.need(http::verb::get)) {
            x.respond(body_response(x.version, x.keep_alive, "application/json", openapi_json()));
        }
        return true;
    }
    if (x.path == "/" || x.path.rfind("/static/", 0) == 0) {
        serve_web_file(x);
        return true;
    }
    return false;
}

// The preview page: public static files (no secrets in them; /v1/* still needs the token).
void Service::serve_web_file(const Exchange &x) {
    const std::string_view name = x.path == "/" ? std::string_view("index.html") : x.path.substr(8);
    for (const WebFile &f : web_files()) {
        if (f.name != name) {
            continue;
        }
        if (x.need(http::verb::get)) {
            const bool html = name.ends_with(".html"), js = name.ends_with(".js");
            Response res = body_response(x.version, x.keep_alive,
                                         html ? "text/html; charset=utf-8"
                                         : js ? "text/javascript; charset=utf-8"
                                              : "text/css; charset=utf-8",
                                         std::string(f.bytes));
            res.set("Content-Security-Policy",
                    "default-src 'self'; img-src 'self' blob: data:; object-src 'none'; "
                    "base-uri 'none'; frame-ancestors 'none'");
            res.set("X-Content-Type-Options", "nosniff");
            res.set(http::field::cache_control, "no-cache");
            x.respond(std::move(res));
        }
        return;
    }
    x.error({ServerCode::not_found, "no such file: " + std::string(x.path)});
}

// GET /v1/samples (the list) and /v1/samples/{name} (one scene document).
void Service::serve_samples(const Exchange &x) {
    if (!x.need(http::verb::get)) {
        return;
    }
    if (x.path == "/v1/samples") {
        nlohmann::json list = nlohmann::json::array();
        for (const Sample &s : samples()) {
            list.push_back({{"name", s.name},
                            {"title", s.title},
                            {"description", s.description},
                            {"url", "/v1/samples/" + s.name}});
        }
        x.respond(json_response(x.version, x.keep_alive, http::status::ok, {{"samples", list}}));
        return;
    }
    const std::string_view name = x.path.substr(12);
    for (const Sample &s : samples()) {
        if (s.name == name) {
            x.respond(body_response(x.version, x.keep_alive, "application/json", s.document));
            return;
        }
    }
    x.error({ServerCode::not_found, "no such sample: " + std::string(name)});
}

// /v1/jobs/{id} (GET: the status, DELETE: cancel) and /v1/jobs/{id}/result (GET: the PNG).
void Service::serve_job(const Exchange &x) {
    std::string id(x.path.substr(9));
    const bool result = id.size() > 7 && id.substr(id.size() - 7) == "/result";
    if (result) {
        id = id.substr(0, id.size() - 7);
    }
    // Only /result reads the PNG; a status poll or a DELETE touches no result bytes.
    const bool with_result = result && x.method != http::verb::delete_;
    auto found = jobs_->get(id, with_result);
    if (!found) {
        x.error(found.error());
        return;
    }
    const std::optional<JobRecord> &job = *found;
    if (!job) {
        x.error({ServerCode::job_not_found,
                 "no job '" + id + "' (finished jobs are kept for a while only)"});
        return;
    }
    if (x.method == http::verb::delete_ && !result) {
        if (auto cancelled = jobs_->cancel(id); !cancelled) {
            x.error(cancelled.error());
            return;
        }
        x.respond(json_response(x.version, x.keep_alive, http::status::ok,
                                {{"id", id}, {"status", "cancelled"}}));
        return;
    }
    if (!x.need(http::verb::get)) {
        return;
    }
    if (!result) {
        x.respond(json_response(x.version, x.keep_alive, http::status::ok, job_status(*job, id)));
        return;
    }
    if (job->status == "failed") {
        x.error(job->error);
    } else if (job->status != "done") {
        x.error({ServerCode::job_not_done, "job '" + id + "' is " + job->status});
    } else {
        // The one copy, into the response, outside the store's lock (Response owns its body).
        const auto &bytes = *job->result;
        const auto format = sniff_format(
            std::span(reinterpret_cast<const std::uint8_t *>(bytes.data()), bytes.size()));
        Response res = body_response(x.version, x.keep_alive,
                                     media_type(format.value_or(ImageFormat::png)).data(), bytes);
        set_notes(res, job->notes);
        x.respond(std::move(res));
    }
}

// POST /v1/render, /v1/tangents, /v1/lint (answered when rendered) and /v1/jobs (queued).
void Service::serve_work(const Exchange &x) {
    const bool render_route = x.path == "/v1/render", jobs_route = x.path == "/v1/jobs";
    if (!render_route && !jobs_route && x.path != "/v1/tangents" && x.path != "/v1/lint") {
        x.error({ServerCode::not_found, "no such endpoint: " + std::string(x.path)});
        return;
    }
    if (!x.need(http::verb::post)) {
        return;
    }
    std::shared_ptr<StoredModel> stored;
    std::optional<JobInput> job = read_job(x, stored);
    if (!job) {
        return;
    }
    if (jobs_route) {
        submit_async(std::move(*job), x.request, x.respond);
        return;
    }
    const std::string etag = etag_of(x.path, *job, stored ? stored->id : std::string());
    if (auto it = x.request.find(http::field::if_none_match);
        it != x.request.end() && it->value() == etag) {
        Response res{http::status::not_modified, x.version};
        res.set(http::field::etag, etag);
        res.keep_alive(x.keep_alive);
        res.prepare_payload();
        x.respond(std::move(res));
        return;
    }
    submit(render_route           ? Work::render
           : x.path == "/v1/lint" ? Work::lint
                                  : Work::tangents,
           std::move(*job), x.request, x.respond, etag, stored);
}

std::optional<JobInput> Service::read_job(const Exchange &x, std::shared_ptr<StoredModel> &stored) {
    const AssetQuery query = split_asset(query_of(x.request));
    static constexpr std::string_view kLintParameters[] = {"max_stretch", "max_skew", "max_seam"};
    auto params = parse_query(query.rest, x.path == "/v1/lint"
                                              ? std::span<const std::string_view>(kLintParameters)
                                              : std::span<const std::string_view>());
    if (!params) {
        x.error(params.error());
        return std::nullopt;
    }
    Result<JobInput> job = JobInput{};
    if (query.asset) {
        if (!x.request.body().empty()) {
            x.error({ErrorCode::invalid_argument,
                     "asset=ID names a stored model: send no body with it (or drop asset= to send "
                     "the model)"});
            return std::nullopt;
        }
        const std::string scope = asset_scope(x.request);
        if (!assets_.find(scope, *query.asset)) {
            x.error(asset_unknown(*query.asset));
            return std::nullopt;
        }
        if (x.path == "/v1/jobs") {
            // An async job carries its model (a Redis job store hands it to any replica).
            auto input = assets_.input(scope, *query.asset);
            if (!input) {
                x.error(asset_unknown(*query.asset));
                return std::nullopt;
            }
            job = *input;
        } else {
            stored = std::make_shared<StoredModel>(StoredModel{scope, *query.asset});
        }
    } else {
        std::string content_type;
        if (auto it = x.request.find(http::field::content_type); it != x.request.end()) {
            content_type = std::string(it->value());
        }
        job = decode_body(content_type, x.request.body());
        if (!job) {
            x.error(job.error());
            return std::nullopt;
        }
    }
    job->params = std::move(params.value());
    if (x.path == "/v1/render" || x.path == "/v1/jobs") {
        if (auto s = negotiate(x.request, job->params); !s) {
            x.error(s.error());
            return std::nullopt;
        }
    }
    if (x.path == "/v1/lint") {
        // Only the thresholds apply (max_stretch, max_skew, max_seam), each checked here.
        LintThresholds thresholds;
        for (const auto &[k, v] : job->params) {
            if (auto s = set_lint_threshold(thresholds, k, v, k); !s) {
                x.error(s.error());
                return std::nullopt;
            }
        }
    }
    if (x.path == "/v1/tangents") {
        // Only basis applies: mikktspace (default) or seed.
        for (const auto &[k, v] : job->params) {
            if (k != "basis") {
                x.error(
                    {ErrorCode::invalid_argument, "/v1/tangents takes only the basis parameter"});
                return std::nullopt;
            }
        }
    }
    return std::move(job).value();
}

LoadLimits Service::limits_for(Clock::time_point deadline) const {
    LoadLimits limits;
    limits.budget.max_bytes = std::size_t(config_.request_memory_mb) << 20;
    limits.budget.deadline = deadline;
    return limits;
}

Result<Artifact> Service::run(Work work, const JobInput &job, RenderContext &context,
                              Clock::time_point deadline, StoredModel *stored) {
    const LoadLimits limits = limits_for(deadline);
    // The last catch of a job: a surprise is an internal error (500), never a dead worker.
    try {
        switch (work) {
        case Work::tangents: return run_tangents(job, limits, stored);
        case Work::lint: return run_lint(job, limits, stored);
        case Work::render: return run_render(job, context, limits, stored);
        }
    } catch (const std::exception &e) {
        return Error{ErrorCode::internal, e.what()};
    }
    return Error{ErrorCode::internal, "unknown work"};
}

Result<std::shared_ptr<SceneCache::Entry>>
Service::scene_of(const JobInput &job, const LoadLimits &limits, StoredModel *stored) {
    if (stored == nullptr) {
        return scenes_.scene(job, limits);
    }
    auto entry = scenes_.asset_scene(
        stored->id,
        [&] {
            auto input = assets_.input(stored->scope, stored->id);
            stored->gone = input == nullptr;
            return input;
        },
        limits);
    return entry;
}

Result<Artifact> Service::run_tangents(const JobInput &request_job, const LoadLimits &limits,
                                       StoredModel *stored) {
    const auto t0 = Clock::now();
    std::shared_ptr<const JobInput> model;
    if (stored != nullptr) {
        model = assets_.input(stored->scope, stored->id);
        if (!model) {
            stored->gone = true;
            return Error{ErrorCode::internal, "the asset is no longer stored"};
        }
    }
    const JobInput &job = model ? *model : request_job;
    const auto &params = request_job.params;
    std::string basis = "mikktspace";
    if (auto it = params.find("basis"); it != params.end()) {
        basis = it->second;
    }
    if (basis != "mikktspace" && basis != "seed") {
        return Error{ErrorCode::invalid_argument, "basis must be mikktspace or seed"};
    }
    const BasisMethod method = basis == "seed" ? BasisMethod::seed : BasisMethod::mikktspace;
    std::vector<std::string> notes;
    auto glb = job.kind == JobInput::Kind::scene_document
                   ? add_tangents_to_document(
                         std::string_view(reinterpret_cast<const char *>(job.body.data()),
                                          job.body.size()),
                         job.files, method, limits, 1, &notes)
                   : add_tangents(job.body, job.files, method, limits, 1, &notes);
    metrics_.stage("basis", seconds_since(t0));
    if (!glb) {
        return glb.error();
    }
    return Artifact{"model/gltf-binary", std::string(glb->begin(), glb->end()),
                    cap_notes(std::move(notes))};
}

Result<Artifact> Service::run_lint(const JobInput &job, const LoadLimits &limits,
                                   StoredModel *stored) {
    const auto t0 = Clock::now();
    auto entry = scene_of(job, limits, stored);
    metrics_.stage("decode", seconds_since(t0));
    // A model the loader refuses as unusable is a lint finding, not a failure.
    if (!entry && entry.error().code != ErrorCode::unusable) {
        return entry.error();
    }
    LintThresholds thresholds;
    for (const auto &[k, v] : job.params) {
        if (auto s = set_lint_threshold(thresholds, k, v, k); !s) {
            return s.error();
        }
    }
    LintReport report =
        entry ? lint_scene((*entry)->document.scene, thresholds) : lint_load_error(entry.error());
    // glTF validation reads the model itself (a stored asset's, when the request names one).
    std::shared_ptr<const JobInput> model;
    if (stored != nullptr) {
        model = assets_.input(stored->scope, stored->id);
    }
    const JobInput *input = stored != nullptr ? model.get() : &job;
    if (input != nullptr) {
        add_gltf_validation(report, validate_job_gltf(*input, limits), !entry);
    }
    return Artifact{"application/json", lint_json(report) + "\n", {}};
}

Result<Artifact> Service::run_render(const JobInput &job, RenderContext &context,
                                     const LoadLimits &limits, StoredModel *stored) {
    auto t0 = Clock::now();
    auto entry = scene_of(job, limits, stored);
    metrics_.stage("decode", seconds_since(t0));
    if (!entry) {
        return entry.error();
    }
    const SceneDocument &doc = (*entry)->document;
    RenderOptions options = doc.options;
    if (auto s = apply_overrides(options, job.params); !s) {
        return s.error();
    }
    if (auto s = apply_job_environment(options, job, limits); !s) {
        return s.error();
    }
    options.budget = limits.budget;
    const auto encoding = encode_options(options);
    if (!encoding) {
        return encoding.error();
    }
    // Before the bases: the whole render's memory (and its frames' work) fits the budget.
    const auto cached = [&]() -> const PreparedGeometry * {
        std::lock_guard lock((*entry)->mutex);
        auto it = (*entry)->geometries.find({int(options.basis), options.anisotropic});
        return it == (*entry)->geometries.end() ? nullptr : it->second.get();
    }();
    if (auto s = check_render_budget(doc.scene, options, cached); !s) {
        return s.error();
    }
    t0 = Clock::now();
    auto geometry = scenes_.geometry(**entry, options.basis, options.anisotropic, limits.budget);
    metrics_.stage("basis", seconds_since(t0));
    if (!geometry) {
        return geometry.error();
    }
    RenderStats stats;
    double encode_ms = -1;
    auto encoded =
        render_answer(context, doc.scene, options, *encoding, &stats, geometry->get(), &encode_ms);
    metrics_.stage("render", (stats.upload_ms + stats.draw_ms) / 1000);
    if (encode_ms >= 0) {
        metrics_.stage("encode", encode_ms / 1000);
    }
    if (!encoded) {
        return encoded.error();
    }
    return Artifact{media_type(encoding->format).data(),
                    std::string(encoded->begin(), encoded->end()),
                    cap_notes(std::move(stats.notes))};
}

JobOutcome Service::render_job(const JobInput &job, RenderContext &context) {
    auto png = run(Work::render, job, context, Clock::now() + config_.render_deadline);
    if (!png) {
        return HttpError(png.error());
    }
    if (auto fits = check_result_size(png->bytes.size(), config_.max_job_bytes); !fits) {
        return HttpError(fits.error());
    }
    return JobResult{std::move(png->bytes), std::move(png->notes)};
}

void Service::submit(Work work, JobInput job, const Request &request, const Responder &respond,
                     const std::string &etag, const std::shared_ptr<StoredModel> &stored,
                     bool immutable) {
    const unsigned version = request.version();
    const bool keep_alive = request.keep_alive();
    const auto deadline = Clock::now() + config_.render_deadline;
    auto shared_job = std::make_shared<JobInput>(std::move(job));
    auto shared_respond = std::make_shared<Responder>(respond);
    const auto result = pool_.submit(
        [this, work, shared_job, shared_respond, version, keep_alive, etag, deadline, stored,
         immutable](RenderContext *context) {
            if (context == nullptr) {
                (*shared_respond)(
                    error_response({ErrorCode::render_deadline,
                                    "the job waited past its deadline (or dot3d is shutting down)"},
                                   version, keep_alive));
                return;
            }
            Result<Artifact> artifact = run(work, *shared_job, *context, deadline, stored.get());
            if (stored && stored->gone) {
                (*shared_respond)(error_response(asset_unknown(stored->id), version, keep_alive));
                return;
            }
            // Work that finished late is refused too; a stop part-way keeps its message (the
            // stage).
            const bool stopped = !artifact && artifact.error().code == ErrorCode::render_deadline;
            if (Clock::now() > deadline && !stopped) {
                artifact = Error{ErrorCode::render_deadline, "the render ran past its deadline"};
            }
            if (!artifact) {
                (*shared_respond)(error_response(artifact.error(), version, keep_alive));
                return;
            }
            Response res =
                artifact_response(std::move(artifact).value(), etag, version, keep_alive);
            if (immutable) {
                res.set(http::field::cache_control, kImmutable);
            }
            (*shared_respond)(std::move(res));
        },
        deadline,
        [shared_respond, version, keep_alive](const std::string &what) {
            (*shared_respond)(error_response({ErrorCode::internal, what}, version, keep_alive));
        });
    if (result == RenderPool::Submit::queue_full) {
        respond(error_response({ServerCode::queue_full,
                                "all render workers are busy and the queue is full; retry later"},
                               version, keep_alive));
    } else if (result == RenderPool::Submit::shutting_down) {
        respond(error_response({ServerCode::shutting_down, "dot3d is shutting down"}, version,
                               keep_alive));
    } else if (result != RenderPool::Submit::accepted) {
        respond(
            error_response({ServerCode::not_ready, pool_.not_ready_reason()}, version, keep_alive));
    }
}

void Service::submit_async(JobInput job, const Request &request, Responder &respond) {
    const unsigned version = request.version();
    const bool keep_alive = request.keep_alive();
    // Idempotency-Key: a client retrying a submission it is unsure of gets the same job back.
    std::string key;
    if (auto it = request.find("Idempotency-Key"); it != request.end()) {
        key = std::string(it->value());
        const bool valid =
            !key.empty() && key.size() <= 128 &&
            key.find_first_not_of(
                "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._:-") ==
                std::string::npos;
        if (!valid) {
            respond(error_response({ErrorCode::invalid_argument,
                                    "Idempotency-Key must be 1 to 128 of A-Z a-z 0-9 . _ : -"},
                                   version, keep_alive));
            return;
        }
    }
    const auto accepted = [&](const std::string &id, bool replayed) {
        Response res = json_response(version, keep_alive, http::status::accepted,
                                     {{"id", id}, {"status", "queued"}});
        res.set(http::field::location, "/v1/jobs/" + id);
        if (replayed) {
            res.set("Idempotent-Replayed", "true");
        }
        respond(std::move(res));
    };
    // The key's job is named to the same request only: the conflict names the key, never the job.
    const auto conflict = [&] {
        respond(error_response({ServerCode::idempotency_conflict,
                                "Idempotency-Key '" + key +
                                    "' was already used with a different request (method, path, "
                                    "query, Content-Type, body or Accept); use a new key"},
                               version, keep_alive));
    };
    const std::string scoped_key = key.empty() ? "" : idempotency_scope(request) + ":" + key;
    const std::string fingerprint = key.empty() ? "" : request_fingerprint(request);
    auto claim = jobs_->submit(std::move(job), scoped_key, fingerprint);
    if (!claim) {
        respond(error_response(claim.error(), version, keep_alive));
        return;
    }
    if (claim->outcome == JobClaim::Outcome::conflict) {
        conflict();
        return;
    }
    accepted(claim->id, claim->outcome == JobClaim::Outcome::replayed);
}

// /v1/assets: POST an upload; /v1/assets/{id}: GET (HEAD) its metadata, PUT an upload under its
// id, DELETE it; /v1/assets/{id}/render: GET a cacheable render. check_route() has checked the
// token, the method and an upload's Content-Type.
void Service::serve_assets(const Exchange &x) {
    if (x.path == "/v1/assets") {
        upload_asset(x, "");
        return;
    }
    std::string id(x.path.substr(11));
    if (id.size() > 7 && id.substr(id.size() - 7) == "/render") {
        render_asset(x, id.substr(0, id.size() - 7));
        return;
    }
    if (x.method == http::verb::put) {
        upload_asset(x, id);
        return;
    }
    const std::string scope = asset_scope(x.request);
    if (x.method == http::verb::delete_) {
        if (!assets_.erase(scope, id)) {
            x.error(asset_unknown(id));
            return;
        }
        Response res{http::status::no_content, x.version};
        res.keep_alive(x.keep_alive);
        res.prepare_payload();
        x.respond(std::move(res));
        return;
    }
    if (!x.need(http::verb::get)) {
        return;
    }
    const std::optional<AssetInfo> info = assets_.find(scope, id);
    if (!info) {
        x.error(asset_unknown(id));
        return;
    }
    nlohmann::json body = {{"id", info->id},
                           {"kind", info->kind},
                           {"bytes", info->bytes},
                           {"stored", info->stored},
                           {"render", "/v1/assets/" + info->id + "/render"}};
    body["triangles"] = info->triangles ? nlohmann::json(*info->triangles) : nlohmann::json();
    x.respond(json_response(x.version, x.keep_alive, http::status::ok, body));
}

// POST /v1/assets (put_id empty) and PUT /v1/assets/{put_id}: decode the body as /v1/render
// would, hash its canonical form, load its scene on a render worker (which checks it and warms
// the scene cache) and store it: 201, or 200 when this scope holds it already.
void Service::upload_asset(const Exchange &x, const std::string &put_id) {
    if (!put_id.empty() && !is_asset_id(put_id)) {
        x.error({ErrorCode::invalid_argument,
                 "'" + put_id +
                     "' is not an asset id: 64 lowercase hex digits, the SHA-256 of "
                     "the canonical upload"});
        return;
    }
    if (!query_of(x.request).empty()) {
        x.error({ErrorCode::invalid_argument, "an upload takes no query parameters"});
        return;
    }
    std::string content_type;
    if (auto it = x.request.find(http::field::content_type); it != x.request.end()) {
        content_type = std::string(it->value());
    }
    auto decoded = decode_body(content_type, x.request.body());
    if (!decoded) {
        x.error(decoded.error());
        return;
    }
    auto input = std::make_shared<const JobInput>(std::move(decoded).value());
    AssetInfo info;
    info.id = asset_id(*input);
    info.kind = asset_kind(*input);
    info.bytes = info.kind == "multipart" ? asset_canonical(*input).size() : input->body.size();
    if (!put_id.empty() && put_id != info.id) {
        x.error({ServerCode::asset_id_mismatch, "the body's canonical SHA-256 is " + info.id +
                                                    ", not " + put_id +
                                                    " (docs/http-api.md says what is hashed)"});
        return;
    }
    const std::string scope = asset_scope(x.request);
    const unsigned version = x.version;
    const bool keep_alive = x.keep_alive;
    const auto stored_answer = [version, keep_alive](const std::string &id, http::status status) {
        Response res = json_response(version, keep_alive, status, {{"id", id}});
        res.set(http::field::location, "/v1/assets/" + id);
        return res;
    };
    if (assets_.find(scope, info.id)) {
        x.respond(stored_answer(info.id, http::status::ok));
        return;
    }
    if (auto fits = assets_.check_fits(info.bytes); !fits) {
        x.error(fits.error());
        return;
    }
    const auto deadline = Clock::now() + config_.render_deadline;
    auto respond = std::make_shared<Responder>(x.respond);
    const auto result = pool_.submit(
        [this, input, info, scope, respond, deadline, stored_answer, version,
         keep_alive](RenderContext *context) mutable {
            if (context == nullptr) {
                (*respond)(error_response(
                    {ErrorCode::render_deadline,
                     "the upload waited past its deadline (or dot3d is shutting down)"},
                    version, keep_alive));
                return;
            }
            const LoadLimits limits = limits_for(deadline);
            Result<std::shared_ptr<SceneCache::Entry>> entry = Error{ErrorCode::internal, ""};
            try {
                entry = scenes_.asset_scene(
                    info.id, [&] { return input; }, limits);
            } catch (const std::exception &e) {
                entry = Error{ErrorCode::internal, e.what()};
            }
            // An unusable model is kept (its lint says why); anything else is refused.
            if (!entry && entry.error().code != ErrorCode::unusable) {
                (*respond)(error_response(entry.error(), version, keep_alive));
                return;
            }
            if (entry) {
                std::size_t triangles = 0;
                for (const auto &p : (*entry)->document.scene.primitives) {
                    triangles += p.indices.size() / 3;
                }
                info.triangles = triangles;
            }
            info.stored = timestamp();
            const std::string id = info.id;
            Status put = Ok{};
            try {
                put = assets_.put(scope, std::move(info), input);
            } catch (const std::exception &e) {
                put = Error{ErrorCode::internal, e.what()};
            }
            if (!put) {
                (*respond)(error_response(put.error(), version, keep_alive));
                return;
            }
            (*respond)(stored_answer(id, http::status::created));
        },
        deadline,
        [respond, version, keep_alive](const std::string &what) {
            (*respond)(error_response({ErrorCode::internal, what}, version, keep_alive));
        });
    if (result == RenderPool::Submit::queue_full) {
        x.error({ServerCode::queue_full,
                 "all render workers are busy and the queue is full; retry later"});
    } else if (result == RenderPool::Submit::shutting_down) {
        x.error({ServerCode::shutting_down, "dot3d is shutting down"});
    } else if (result != RenderPool::Submit::accepted) {
        x.error({ServerCode::not_ready, pool_.not_ready_reason()});
    }
}

// GET /v1/assets/{id}/render?...: the stored asset rendered with the query's parameters. The
// ETag is the id's and the parameters' (asset_render_etag), so If-None-Match is answered 304
// before the asset is even looked up: a client's cached copy stays valid on any replica.
void Service::render_asset(const Exchange &x, const std::string &id) {
    const AssetQuery query = split_asset(query_of(x.request));
    if (query.asset) {
        x.error(
            {ErrorCode::invalid_argument, "the path names the asset: drop asset= from the query"});
        return;
    }
    auto params = parse_query(query.rest);
    if (!params) {
        x.error(params.error());
        return;
    }
    // Accept chooses the format here as on /v1/render; the tag covers the format it chose.
    if (auto s = negotiate(x.request, *params); !s) {
        x.error(s.error());
        return;
    }
    const std::string etag = asset_render_etag(id, *params);
    if (auto it = x.request.find(http::field::if_none_match);
        it != x.request.end() && it->value() == etag) {
        Response res{http::status::not_modified, x.version};
        res.set(http::field::etag, etag);
        res.set(http::field::cache_control, kImmutable);
        res.set(http::field::vary, "Accept");
        res.keep_alive(x.keep_alive);
        res.prepare_payload();
        x.respond(std::move(res));
        return;
    }
    const std::string scope = asset_scope(x.request);
    if (!assets_.find(scope, id)) {
        x.error(asset_unknown(id));
        return;
    }
    JobInput job;
    job.params = std::move(params.value());
    submit(Work::render, std::move(job), x.request, x.respond, etag,
           std::make_shared<StoredModel>(StoredModel{scope, id}), true);
}

} // namespace dot3::server
