#pragma once
// Prometheus metrics of dot3d (text exposition format 0.0.4).

#include <array>
#include <map>
#include <mutex>
#include <optional>
#include <string>

namespace dot3::server {

class Metrics {
  public:
    /// One finished request: its route (e.g. "/v1/render"), status and latency.
    void request(const std::string &route, int status, double seconds);
    /// Time spent in a stage: "decode", "basis", "render", "encode".
    void stage(const std::string &name, double seconds);
    /// The text of GET /metrics; queue depth, in-flight jobs and the job store's counts
    /// (JobCounts: `jobs_rendered` only where the store counts them) are sampled by the caller.
    std::string text(int queue_depth, int in_flight, int jobs_stored,
                     std::optional<long long> jobs_rendered) const;

  private:
    static constexpr std::array<double, 12> kBuckets = {0.005, 0.01, 0.025, 0.05, 0.1, 0.25,
                                                        0.5,   1,    2.5,   5,    10,  30};
    struct Histogram {
        std::array<std::uint64_t, kBuckets.size()> counts{};
        std::uint64_t count = 0;
        double sum = 0;
        void observe(double v);
    };
    mutable std::mutex mutex_;
    std::map<std::pair<std::string, int>, std::uint64_t> requests_;
    std::map<std::string, Histogram> latency_;
    std::map<std::string, Histogram> stages_;
};

} // namespace dot3::server
