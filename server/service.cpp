#include "service.hpp"

#include <nlohmann/json.hpp>

#include <string_view>

namespace dot3::server {

namespace {

Response json_response(const Request &request, http::status status, const nlohmann::json &body) {
    Response res{status, request.version()};
    res.set(http::field::content_type, "application/json");
    res.set(http::field::cache_control, "no-store");
    res.body() = body.dump() + "\n";
    res.keep_alive(request.keep_alive());
    res.prepare_payload();
    return res;
}

std::string_view path_of(const Request &request) {
    std::string_view target(request.target().data(), request.target().size());
    return target.substr(0, target.find('?'));
}

} // namespace

Service::Service(const Config &config)
    : config_(config), pool_(config.workers, config.queue, ContextOptions::from_environment()) {}

Response Service::readyz(const Request &request) {
    if (shutting_down()) {
        return error_response(http::status::service_unavailable, "shutting_down", "dot3d is shutting down",
                              request.version(), request.keep_alive());
    }
    if (!pool_.ready()) {
        return error_response(http::status::service_unavailable, "not_ready", pool_.not_ready_reason(),
                              request.version(), request.keep_alive());
    }
    return json_response(request, http::status::ok, {{"status", "ready"}, {"renderer", pool_.renderer()}});
}

void Service::handle(Request request, Responder respond) {
    const std::string_view path = path_of(request);
    const bool get = request.method() == http::verb::get || request.method() == http::verb::head;
    if (path == "/healthz") {
        if (!get) {
            respond(error_response(http::status::method_not_allowed, "method_not_allowed", "use GET",
                                   request.version(), request.keep_alive()));
            return;
        }
        respond(json_response(request, http::status::ok, {{"status", "ok"}}));
        return;
    }
    if (path == "/readyz") {
        if (!get) {
            respond(error_response(http::status::method_not_allowed, "method_not_allowed", "use GET",
                                   request.version(), request.keep_alive()));
            return;
        }
        respond(readyz(request));
        return;
    }
    respond(error_response(http::status::not_found, "not_found",
                           "no such endpoint: " + std::string(path), request.version(), request.keep_alive()));
}

} // namespace dot3::server
