// Rendering must not allocate once the output buffer is warmed up. Counts operator new calls in
// this test binary (test-only global state).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>

#include "tools/sim/raytracer.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace refmap::sim {
namespace {

TEST(Allocation, RenderScanDoesNotAllocateAfterWarmUp) {
  const Simulator sim(
      load_scene(std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes/office-mirror.yaml"));
  RenderedScan scan;
  sim.render_scan(0.0, scan);  // warm-up: sizes the buffer
  const long before = g_allocations.load();
  for (int k = 1; k < 50; ++k) sim.render_scan(k * 0.025, scan);
  sim.render_scan(2.0, ScanOptions{100, 900}, scan);
  EXPECT_EQ(g_allocations.load() - before, 0);
}

}  // namespace
}  // namespace refmap::sim
