// Counts heap allocations in a benchmark binary (replaces the global operator new), so that
// "no allocation per scan in steady state" is measured, not assumed.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace refmap::bench {
inline std::atomic<std::size_t> g_allocations{0};
}  // namespace refmap::bench

// noinline: g++ 12 otherwise sees malloc/free pairs through the inlined replacements and warns
// (-Wmismatched-new-delete) about correct code.
[[gnu::noinline]] void* operator new(std::size_t size) {
  refmap::bench::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
