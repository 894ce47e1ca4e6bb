#include "dot3/process.hpp"

#include <malloc.h>

#include <cstdlib>
#include <cstring>

namespace dot3 {

bool configure_process_allocator() {
    const char *env = std::getenv("DOT3_MALLOC_TUNING");
    if (env != nullptr && std::strcmp(env, "0") == 0) {
        return false;
    }
    // llvmpipe frees and reallocates its tile and vertex buffers on every draw. With glibc's
    // defaults those blocks are above the dynamic mmap threshold, so each free unmaps them and
    // the next draw page-faults every page in again.
    bool ok = mallopt(M_ARENA_MAX, 1) == 1;
    ok = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1 && ok;
    ok = mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024) == 1 && ok;
    ok = mallopt(M_TOP_PAD, 64 * 1024 * 1024) == 1 && ok;
    return ok;
}

} // namespace dot3
