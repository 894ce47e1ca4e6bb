// server/job_store.cpp: the in-process job store's bounds and Idempotency-Key claims.

#include "job_store.hpp"

#include <gtest/gtest.h>

namespace {

using dot3::server::JobClaim;
using dot3::server::JobStore;

std::string finished(JobStore &jobs, std::size_t bytes) {
    std::string id = jobs.create();
    EXPECT_TRUE(jobs.start(id));
    jobs.finish(id, std::string(bytes, 'p'));
    return id;
}

TEST(JobStore, StatusReadLeavesTheResultOutAndResultReadsShareIt) {
    JobStore jobs(std::chrono::seconds(600), 10, 1000);
    const std::string id = finished(jobs, 500);
    auto status = jobs.get(id, false);
    ASSERT_TRUE(status);
    EXPECT_EQ(status->status, "done");
    EXPECT_EQ(status->result, nullptr);
    auto a = jobs.get(id, true), b = jobs.get(id, true);
    ASSERT_TRUE(a && a->result && b && b->result);
    EXPECT_EQ(a->result->size(), 500u);
    EXPECT_EQ(a->result.get(), b->result.get())
        << "each read shares the stored bytes, none copies them";
}

TEST(JobStore, KeepsResultBytesWithinTheBudgetDroppingTheOldestFinished) {
    JobStore jobs(std::chrono::seconds(600), 100, 1000);
    const std::string failed = jobs.create();
    jobs.fail(failed, {dot3::ErrorCode::unusable, "bad mesh"});
    const std::string queued = jobs.create();
    const std::string a = finished(jobs, 400), b = finished(jobs, 400);
    EXPECT_EQ(jobs.result_bytes(), 800u);
    const std::string c = finished(jobs, 400); // 1200 > 1000: a goes
    EXPECT_FALSE(jobs.get(a, false));
    EXPECT_TRUE(jobs.get(b, false));
    EXPECT_TRUE(jobs.get(c, false));
    EXPECT_EQ(jobs.result_bytes(), 800u);
    const std::string d = finished(jobs, 1000); // exactly the budget: everything older goes
    EXPECT_FALSE(jobs.get(b, false));
    EXPECT_FALSE(jobs.get(c, false));
    EXPECT_TRUE(jobs.get(d, true)->result);
    EXPECT_EQ(jobs.result_bytes(), 1000u);
    // Jobs holding no bytes are not dropped for bytes.
    EXPECT_EQ(jobs.get(failed, false)->status, "failed");
    EXPECT_EQ(jobs.get(queued, false)->status, "queued");
    // Deleting a finished job gives its bytes back.
    EXPECT_TRUE(jobs.cancel(d));
    EXPECT_EQ(jobs.result_bytes(), 0u);
}

TEST(JobStore, AResultLargerThanTheBudgetIsTooLargeNamingBothSizes) {
    EXPECT_TRUE(dot3::server::check_result_size(1000, 1000));
    auto s = dot3::server::check_result_size(1001, 1000);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, dot3::ErrorCode::too_large);
    EXPECT_NE(s.error().message.find("1001"), std::string::npos) << s.error().message;
    EXPECT_NE(s.error().message.find("1000"), std::string::npos) << s.error().message;
}

TEST(JobStore, AnIdempotencyKeyReplaysOnlyTheRequestItWasMadeFor) {
    JobStore jobs(std::chrono::seconds(600), 100, 1000);
    const JobClaim first = jobs.create("scope:k", "fingerprint-1");
    ASSERT_EQ(first.outcome, JobClaim::Outcome::created);
    const JobClaim again = jobs.create("scope:k", "fingerprint-1");
    EXPECT_EQ(again.outcome, JobClaim::Outcome::replayed);
    EXPECT_EQ(again.id, first.id);
    const JobClaim other = jobs.create("scope:k", "fingerprint-2");
    EXPECT_EQ(other.outcome, JobClaim::Outcome::conflict);
    EXPECT_EQ(other.id, "") << "a conflict names no job";
    EXPECT_EQ(jobs.create("other-scope:k", "fingerprint-2").outcome, JobClaim::Outcome::created);
    // Once its job is gone the key names nothing.
    jobs.cancel(first.id);
    jobs.cancel(first.id);
    EXPECT_EQ(jobs.create("scope:k", "fingerprint-2").outcome, JobClaim::Outcome::created);
}

} // namespace
