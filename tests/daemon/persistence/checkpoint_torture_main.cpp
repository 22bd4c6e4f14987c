// Test helper: writes checkpoints of generation N, N+1, ... into a directory through
// CheckpointStore, as fast as it can, until it is killed. Each generation's bytes are
// generation_bytes(n), so a test can tell exactly which one a file holds. It writes one line
// to stdout when it is about to start writing, so that the test's kill times count from there
// and not from a process start-up that a sanitizer build makes ten times slower.
//   refmap-checkpoint-torture <directory> <first generation>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "daemon/persistence/checkpoint_store.hpp"
#include "tests/daemon/persistence/persistence_support.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s <directory> <first generation>\n", argv[0]);
    return 2;
  }
  refmap::persistence::CheckpointStore store(argv[1]);
  std::puts("writing");
  std::fflush(stdout);
  for (std::uint64_t g = std::strtoull(argv[2], nullptr, 10);; ++g) {
    const auto written = store.write(refmap::persistence::testing::generation_bytes(g));
    if (!written) {
      std::fprintf(stderr, "%s\n", written.error().message.c_str());
      return 1;
    }
  }
}
