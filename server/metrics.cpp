#include "metrics.hpp"

#include <sstream>

namespace dot3::server {

void Metrics::Histogram::observe(double v) {
    for (std::size_t i = 0; i < kBuckets.size(); ++i) {
        if (v <= kBuckets[i]) {
            ++counts[i];
        }
    }
    ++count;
    sum += v;
}

void Metrics::request(const std::string &route, int status, double seconds) {
    std::lock_guard lock(mutex_);
    ++requests_[{route, status}];
    latency_[route].observe(seconds);
}

void Metrics::stage(const std::string &name, double seconds) {
    std::lock_guard lock(mutex_);
    stages_[name].observe(seconds);
}

std::string Metrics::text(int queue_depth, int in_flight, int jobs_stored,
                          std::optional<long long> jobs_rendered) const {
    std::lock_guard lock(mutex_);
    std::ostringstream out;
    const auto histogram = [&](const std::string &metric, const std::string &label,
                               const std::string &value, const Histogram &h) {
        for (std::size_t i = 0; i < kBuckets.size(); ++i) {
            out << metric << "_bucket{" << label << "=\"" << value << "\",le=\"" << kBuckets[i]
                << "\"} " << h.counts[i] << "\n";
        }
        out << metric << "_bucket{" << label << "=\"" << value << "\",le=\"+Inf\"} " << h.count
            << "\n";
        out << metric << "_sum{" << label << "=\"" << value << "\"} " << h.sum << "\n";
        out << metric << "_count{" << label << "=\"" << value << "\"} " << h.count << "\n";
    };
    out << "# HELP dot3_requests_total HTTP requests answered, by route and status.\n"
        << "# TYPE dot3_requests_total counter\n";
    for (const auto &[key, n] : requests_) {
        out << "dot3_requests_total{route=\"" << key.first << "\",status=\"" << key.second << "\"} "
            << n << "\n";
    }
    out << "# HELP dot3_request_duration_seconds Time from a request's arrival to its answer.\n"
        << "# TYPE dot3_request_duration_seconds histogram\n";
    for (const auto &[route, h] : latency_) {
        histogram("dot3_request_duration_seconds", "route", route, h);
    }
    out << "# HELP dot3_stage_duration_seconds Time per stage of a job: decode, basis, render, "
           "encode.\n"
        << "# TYPE dot3_stage_duration_seconds histogram\n";
    for (const auto &[stage, h] : stages_) {
        histogram("dot3_stage_duration_seconds", "stage", stage, h);
    }
    out << "# HELP dot3_queue_depth Render jobs waiting for a worker.\n# TYPE dot3_queue_depth "
           "gauge\n"
        << "dot3_queue_depth " << queue_depth << "\n"
        << "# HELP dot3_in_flight Render jobs being rendered now.\n# TYPE dot3_in_flight gauge\n"
        << "dot3_in_flight " << in_flight << "\n"
        << "# HELP dot3_jobs_stored Async jobs held by this replica's store.\n# TYPE "
           "dot3_jobs_stored gauge\n"
        << "dot3_jobs_stored " << jobs_stored << "\n";
    if (jobs_rendered) {
        out << "# HELP dot3_jobs_rendered_total Redis jobs this replica rendered to completion.\n"
            << "# TYPE dot3_jobs_rendered_total counter\ndot3_jobs_rendered_total "
            << *jobs_rendered << "\n";
    }
    return out.str();
}

} // namespace dot3::server
