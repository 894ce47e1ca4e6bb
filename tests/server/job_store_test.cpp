// server/job_store.cpp: the in-process job store's Idempotency-Key claims.

#include "job_store.hpp"

#include <gtest/gtest.h>

namespace {

using dot3::server::JobClaim;
using dot3::server::JobStore;

TEST(JobStore, AnIdempotencyKeyReplaysOnlyTheRequestItWasMadeFor) {
    JobStore jobs(std::chrono::seconds(600), 100);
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
