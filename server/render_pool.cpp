#include "render_pool.hpp"

#include <nlohmann/json.hpp>

#include <exception>
#include <iostream>

namespace dot3::server {

RenderPool::RenderPool(int workers, int queue_limit, ContextOptions options)
    : options_(options), queue_limit_(queue_limit) {
    for (int i = 0; i < workers; ++i) {
        threads_.emplace_back([this, i] { worker_main(i); });
    }
}

RenderPool::~RenderPool() {
    shutdown(Clock::now());
}

RenderPool::Submit RenderPool::submit(Job job, Clock::time_point deadline, Failed failed) {
    std::lock_guard lock(mutex_);
    if (stopping_) {
        return Submit::shutting_down;
    }
    if (ready_workers_.load() == 0) {
        return Submit::not_ready;
    }
    if (int(queue_.size()) >= queue_limit_ + (int(threads_.size()) - in_flight_.load())) {
        // Idle workers take jobs at once, so they add to what may wait.
        return Submit::queue_full;
    }
    queue_.push_back(Item{std::move(job), deadline, std::move(failed)});
    wake_.notify_one();
    return Submit::accepted;
}

std::string RenderPool::not_ready_reason() const {
    std::lock_guard lock(mutex_);
    return first_error_.empty() ? "the render context is still starting" : first_error_;
}

std::string RenderPool::renderer() const {
    std::lock_guard lock(mutex_);
    return renderer_;
}

int RenderPool::queued() const {
    std::lock_guard lock(mutex_);
    return int(queue_.size());
}

// The worker's last catch: a job that throws is logged and, when it gave one, its `failed` answers
// it; the worker goes on to the next job (an exception leaving its thread would std::terminate
// dot3d, dropping every connection).
void RenderPool::run_job(Item &item, RenderContext *context) {
    std::string what;
    try {
        item.job(context);
        return;
    } catch (const std::exception &e) {
        what = e.what();
    } catch (...) {
        what = "an exception that is not a std::exception";
    }
    try {
        const nlohmann::json line = {{"event", "job_failed"}, {"error", what}};
        std::cerr << line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n"
                  << std::flush;
        if (item.failed) {
            item.failed(what);
        }
    } catch (...) {
        // Nothing more can be said; the worker must live.
    }
}

void RenderPool::worker_main(int) {
    std::unique_ptr<RenderContext> context;
    auto created = RenderContext::create(options_);
    Status healthy = created ? created.value()->self_test() : Status(created.error());
    {
        std::lock_guard lock(mutex_);
        if (created && healthy) {
            context = std::move(created.value());
            if (renderer_.empty()) {
                renderer_ = context->info().renderer;
            }
            ready_workers_.fetch_add(1);
        } else if (first_error_.empty()) {
            const Error &e = created ? healthy.error() : created.error();
            first_error_ = std::string(to_string(e.code)) + ": " + e.message;
        }
    }
    if (!context) {
        return; // submit() refuses jobs while no worker is ready
    }
    for (;;) {
        Item item;
        {
            std::unique_lock lock(mutex_);
            wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
            if (queue_.empty()) {
                break; // stopping and nothing left
            }
            item = std::move(queue_.front());
            queue_.pop_front();
            in_flight_.fetch_add(1);
        }
        const auto now = Clock::now();
        const bool expired = now > item.deadline || now > drain_deadline_;
        run_job(item, expired ? nullptr : context.get());
        in_flight_.fetch_sub(1);
    }
    ready_workers_.fetch_sub(1);
}

void RenderPool::shutdown(Clock::time_point deadline) {
    {
        std::lock_guard lock(mutex_);
        if (stopping_ && threads_.empty()) {
            return;
        }
        stopping_ = true;
        drain_deadline_ = deadline;
        wake_.notify_all();
    }
    for (auto &t : threads_) {
        if (t.joinable()) {
            t.join();
        }
    }
    threads_.clear();
    // Whatever no worker took (none was healthy) is still answered, as not rendered.
    std::deque<Item> left;
    {
        std::lock_guard lock(mutex_);
        left.swap(queue_);
    }
    for (Item &item : left) {
        run_job(item, nullptr);
    }
}

} // namespace dot3::server
