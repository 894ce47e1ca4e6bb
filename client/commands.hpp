#pragma once
// The dot3 CLI's commands. Exit codes (README, "The dot3 CLI"): 0 ok, 1 a check failed, 2 bad usage
// or input, 3 server or network failure.

#include <string>
#include <vector>

namespace dot3::client {

inline constexpr int kExitOk = 0, kExitCheckFailed = 1, kExitUsage = 2, kExitServer = 3;

std::string usage();
int run_command(const std::string &command, const std::vector<std::string> &args);

} // namespace dot3::client
