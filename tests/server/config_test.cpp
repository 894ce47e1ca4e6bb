// dot3d's start-up configuration (server/config.cpp), through the real binary: what it refuses
// to start with, and what --help lists.

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

struct Exit {
    int status = -1; ///< exit status; 124 when it was still running after 10 s (it started)
    std::string output;
};

// Runs dot3d with `env` (shell assignments) and flags, on a free port, for 10 s at most.
Exit run_dot3d(const std::string &env, const std::string &flags) {
    const std::string command =
        env + " timeout 10 " DOT3D_BIN " --listen 127.0.0.1:0 " + flags + " 2>&1";
    Exit r;
    FILE *p = popen(command.c_str(), "r");
    char buf[4096];
    std::size_t n = 0;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) {
        r.output.append(buf, n);
    }
    const int status = pclose(p);
    r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

TEST(Config, EmptyOrBlankTokenIsAStartUpError) {
    for (const char *env :
         {"DOT3_TOKEN=", "DOT3_TOKEN='   '", "DOT3_TOKEN=\"$(printf ' \\t\\n')\""}) {
        const Exit r = run_dot3d(env, "");
        EXPECT_EQ(r.status, 2) << env << ": " << r.output;
        EXPECT_NE(r.output.find("DOT3_TOKEN"), std::string::npos) << r.output;
    }
    char path[] = "/tmp/dot3-blank-token-XXXXXX";
    const int fd = mkstemp(path);
    ASSERT_EQ(write(fd, " \n\t\n", 4), 4);
    close(fd);
    const Exit file = run_dot3d("", std::string("--token-file ") + path);
    EXPECT_EQ(file.status, 2) << file.output;
    EXPECT_NE(file.output.find("empty or blank"), std::string::npos) << file.output;
    std::remove(path);
}

TEST(Config, InflightBodyLimitBelowTheBodyLimitIsAStartUpError) {
    const Exit r = run_dot3d("", "--body-limit 2000000 --inflight-body-limit 1000000");
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("--inflight-body-limit"), std::string::npos) << r.output;
    const Exit env = run_dot3d("DOT3_INFLIGHT_BODY_LIMIT=1000000", "--body-limit 2000000");
    EXPECT_EQ(env.status, 2) << env.output;
}

TEST(Config, HelpListsTheHttpHardeningFlags) {
    const Exit r = run_dot3d("", "--help");
    EXPECT_EQ(r.status, 0) << r.output;
    for (const char *f : {"--inflight-body-limit", "DOT3_INFLIGHT_BODY_LIMIT", "--allowed-origins",
                          "DOT3_ALLOWED_ORIGINS", "--allowed-hosts", "DOT3_ALLOWED_HOSTS"}) {
        EXPECT_NE(r.output.find(f), std::string::npos) << f;
    }
}

} // namespace
