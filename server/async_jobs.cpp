#include "async_jobs.hpp"

#include "job_store.hpp"
#include "redis_jobs.hpp"

#include <utility>

namespace dot3::server {

std::unique_ptr<AsyncJobs> make_async_jobs(const Config &config, RenderPool &pool,
                                           AsyncJobs::Renderer render) {
    if (!config.jobs_redis.empty()) {
        return std::make_unique<RedisJobs>(config, pool, std::move(render));
    }
    return std::make_unique<InProcessJobs>(config, pool, std::move(render));
}

} // namespace dot3::server
