// Rendering must not allocate once the output buffer is warmed up. Counts operator new calls in
// this test binary (test-only global state).
#include <gtest/gtest.h>

#include "tools/bench/allocation_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>

#include "tools/sim/raytracer.hpp"

using refmap::bench::g_allocations;

namespace refmap::sim {
namespace {

TEST(Allocation, RenderScanDoesNotAllocateAfterWarmUp) {
  const Simulator sim(
      load_scene(std::filesystem::path(REFMAP_SOURCE_DIR) / "config/scenes/office-mirror.yaml"));
  RenderedScan scan;
  sim.render_scan(0.0, scan);  // warm-up: sizes the buffer
  const std::size_t before = g_allocations.load();
  for (int k = 1; k < 50; ++k) sim.render_scan(k * 0.025, scan);
  sim.render_scan(2.0, ScanOptions{100, 900}, scan);
  EXPECT_EQ(g_allocations.load() - before, 0u);
}

}  // namespace
}  // namespace refmap::sim
