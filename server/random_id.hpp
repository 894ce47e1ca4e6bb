#pragma once
// Random identifiers from the kernel's CSPRNG (getrandom(2)): job ids, request ids, replica names.
// Job ids are capabilities (whoever knows one may read and delete the job), so they must not be
// predictable from ids seen before, as the outputs of a seeded std::mt19937_64 are.

#include <cstddef>
#include <string>

namespace dot3::server {

/// `bytes` random bytes from getrandom(2) as 2 * bytes lowercase hex digits. Never fails: the
/// kernel's pool is seeded once the system is up; a getrandom that cannot answer aborts.
std::string random_hex(std::size_t bytes);

/// Bytes of a job id (128 bits: 32 hex digits).
constexpr std::size_t kJobIdBytes = 16;

} // namespace dot3::server
