#pragma once
// Process-wide settings that dot3's binaries apply at start-up.

namespace dot3 {

/// Tunes glibc malloc for llvmpipe's pattern of allocating and freeing large buffers on every
/// draw: one arena, a 32 MiB mmap threshold, a 1 GiB trim threshold and 64 MiB top pad, so freed
/// render buffers are reused instead of being unmapped and faulted in again. Call once, first
/// thing in main(), before any thread starts. DOT3_MALLOC_TUNING=0 in the environment skips it
/// (for measuring the difference). Returns whether the settings were applied.
bool configure_process_allocator();

} // namespace dot3
