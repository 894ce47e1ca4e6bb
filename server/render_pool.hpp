#pragma once
// A bounded queue of render jobs feeding worker threads, each of which owns one RenderContext
// for its whole life (a GL context is current on one thread at a time).

#include "dot3/render_context.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace dot3::server {

class RenderPool {
  public:
    using Clock = std::chrono::steady_clock;
    /// A job runs on a worker thread. It gets the worker's context, or nullptr when the job's
    /// deadline passed while it waited (it must then answer 503 without rendering).
    using Job = std::function<void(RenderContext *)>;
    /// Called on the worker, with the exception's what(), when a job throws instead of answering:
    /// it answers the job as failed (an internal error). The pool logs the exception either way
    /// and the worker goes on.
    using Failed = std::function<void(const std::string &what)>;

    enum class Submit { accepted, queue_full, shutting_down, not_ready };

    /// Starts `workers` threads; each creates its context and runs the self-test.
    RenderPool(int workers, int queue_limit, ContextOptions options);
    ~RenderPool();
    RenderPool(const RenderPool &) = delete;
    RenderPool &operator=(const RenderPool &) = delete;

    /// Queues a job unless the queue is at its limit (jobs being rendered do not count).
    Submit submit(Job job, Clock::time_point deadline, Failed failed = {});

    /// True once at least one worker's context passed its self-test.
    bool ready() const { return ready_workers_.load() > 0; }
    /// Why no worker is ready, when none is (the first context error).
    std::string not_ready_reason() const;
    /// GL_RENDERER of the first ready worker ("" before).
    std::string renderer() const;

    int queued() const;
    int in_flight() const { return in_flight_.load(); }

    /// Stops taking jobs, lets the workers finish what is queued and running, up to `deadline`
    /// (jobs still queued then run with a null context, i.e. are answered 503), and joins them.
    void shutdown(Clock::time_point deadline);

  private:
    struct Item {
        Job job;
        Clock::time_point deadline;
        Failed failed;
    };
    void worker_main(int index);
    void run_job(Item &item, RenderContext *context);

    ContextOptions options_;
    int queue_limit_;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<Item> queue_;
    bool stopping_ = false;
    Clock::time_point drain_deadline_ = Clock::time_point::max();
    std::atomic<int> ready_workers_{0};
    std::atomic<int> in_flight_{0};
    std::string first_error_;
    std::string renderer_;
    std::vector<std::thread> threads_;
};

} // namespace dot3::server
