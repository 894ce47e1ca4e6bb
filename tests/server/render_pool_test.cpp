// The render pool on a real EGL context (Mesa llvmpipe): a job that throws is answered through
// its failure callback and logged, and the worker lives on to run the next job.

#include "render_pool.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <future>
#include <stdexcept>
#include <thread>

namespace {

using dot3::server::RenderPool;

// Waits (not a timed assertion: a slow machine only waits longer) for the worker's context.
bool wait_ready(const RenderPool &pool) {
    for (int i = 0; i < 1200 && !pool.ready(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return pool.ready();
}

TEST(RenderPool, ThrowingJobFailsAndTheWorkerRunsTheNext) {
    RenderPool pool(1, 4, dot3::ContextOptions::from_environment());
    ASSERT_TRUE(wait_ready(pool)) << pool.not_ready_reason();
    const auto deadline = RenderPool::Clock::now() + std::chrono::minutes(5);
    std::promise<std::string> std_failure, other_failure;
    std::promise<bool> next_ran;
    ASSERT_EQ(pool.submit([](dot3::RenderContext *) { throw std::runtime_error("boom"); }, deadline,
                          [&](const std::string &what) { std_failure.set_value(what); }),
              RenderPool::Submit::accepted);
    ASSERT_EQ(pool.submit([](dot3::RenderContext *) { throw 42; }, deadline,
                          [&](const std::string &what) { other_failure.set_value(what); }),
              RenderPool::Submit::accepted);
    // A job without a failure callback that throws is logged only.
    ASSERT_EQ(
        pool.submit([](dot3::RenderContext *) { throw std::logic_error("unanswered"); }, deadline),
        RenderPool::Submit::accepted);
    ASSERT_EQ(
        pool.submit([&](dot3::RenderContext *context) { next_ran.set_value(context != nullptr); },
                    deadline),
        RenderPool::Submit::accepted);
    EXPECT_EQ(std_failure.get_future().get(), "boom");
    EXPECT_EQ(other_failure.get_future().get(), "an exception that is not a std::exception");
    EXPECT_TRUE(next_ran.get_future().get()) << "the worker's context is gone";
    EXPECT_TRUE(pool.ready());
    pool.shutdown(RenderPool::Clock::now() + std::chrono::seconds(30));
    EXPECT_EQ(pool.in_flight(), 0);
}

} // namespace
