#include "daemon/persistence/checkpoint_store.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "tests/daemon/persistence/persistence_support.hpp"

extern char** environ;

namespace refmap::persistence {
namespace {

namespace fs = std::filesystem;
using testing::generation_bytes;
using testing::ScratchDir;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void put(const fs::path& p, std::string_view bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::size_t count_starting(const fs::path& dir, std::string_view prefix) {
  std::size_t n = 0;
  for (const auto& name : names_in(dir)) n += name.starts_with(prefix) ? 1 : 0;
  return n;
}

const slam::TsdGridOptions kDefaultGrid{};

class CheckpointStoreTest : public ::testing::Test {
 protected:
  void SetUp() override { spdlog::set_level(spdlog::level::off); }
};

TEST_F(CheckpointStoreTest, WriteThenLoadAndNoFileIsNone) {
  ScratchDir dir("store_basic");
  CheckpointStore store(dir.path() / "state");  // created on the first write
  EXPECT_EQ(store.load(kDefaultGrid).status, LoadStatus::None);

  const std::string bytes = generation_bytes(11);
  const Expected<WriteReport> w = store.write(bytes);
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_EQ(w->bytes, bytes.size());
  EXPECT_GE(w->duration_ms, 0.0);
  EXPECT_EQ(slurp(store.path()), bytes);
  EXPECT_FALSE(fs::exists(store.temporary_path()));

  const LoadResult r = store.load(kDefaultGrid);
  ASSERT_EQ(r.status, LoadStatus::Loaded);
  EXPECT_FALSE(r.from_previous);
  EXPECT_FALSE(r.error);
  EXPECT_EQ(r.checkpoint->state.scans, 11u);
  EXPECT_TRUE(testing::same_cells(r.checkpoint->state.grid, testing::synthetic_state(11).grid));
  EXPECT_EQ(r.checkpoint->objects, testing::synthetic_objects(11));
  EXPECT_EQ(r.checkpoint->metadata["generation"], 11);

  // The second write keeps the first as the previous generation.
  ASSERT_TRUE(store.write(generation_bytes(12)));
  EXPECT_EQ(slurp(store.path()), generation_bytes(12));
  EXPECT_EQ(slurp(store.previous_path()), generation_bytes(11));
  EXPECT_EQ(names_in(store.directory()),
            (std::vector<std::string>{"checkpoint.rfmc", "checkpoint.rfmc.prev"}));
}

TEST_F(CheckpointStoreTest, TruncatedFilesAreSetAsideNeverUsed) {
  ScratchDir dir("store_truncated");
  CheckpointStore store(dir.path(), /*keep_previous=*/false);
  const std::string bytes = generation_bytes(5);
  // A dense sample of lengths: the whole header and every section boundary region, then a
  // stride through the rest.
  std::vector<std::size_t> lengths;
  for (std::size_t n = 0; n < bytes.size(); n += n < 256 ? 1 : 997) lengths.push_back(n);
  lengths.push_back(bytes.size() - 1);
  for (const std::size_t n : lengths) {
    SCOPED_TRACE("length " + std::to_string(n));
    put(store.path(), std::string_view(bytes).substr(0, n));
    const LoadResult r = store.load(kDefaultGrid);
    ASSERT_EQ(r.status, LoadStatus::Damaged);
    ASSERT_TRUE(r.error);
    EXPECT_EQ(r.error->kind, CheckpointErrorKind::Truncated);
    EXPECT_FALSE(r.checkpoint);
    ASSERT_EQ(r.set_aside.size(), 1u);
    EXPECT_TRUE(r.set_aside[0].filename().string().starts_with("checkpoint.rfmc.damaged-"));
    EXPECT_EQ(slurp(r.set_aside[0]).size(), n);  // kept for inspection, byte for byte
    EXPECT_FALSE(fs::exists(store.path()));
  }
  // Every damaged file got its own name (same second: a numbered suffix).
  EXPECT_EQ(count_starting(store.directory(), "checkpoint.rfmc.damaged-"), lengths.size());
  // Now nothing is there to load.
  EXPECT_EQ(store.load(kDefaultGrid).status, LoadStatus::None);
}

TEST_F(CheckpointStoreTest, AFlippedByteFallsBackToThePreviousGeneration) {
  ScratchDir dir("store_flip");
  CheckpointStore store(dir.path());
  ASSERT_TRUE(store.write(generation_bytes(1)));
  ASSERT_TRUE(store.write(generation_bytes(2)));
  std::string bytes = slurp(store.path());
  bytes[bytes.size() / 3] ^= 0x04;
  put(store.path(), bytes);

  const LoadResult r = store.load(kDefaultGrid);
  ASSERT_EQ(r.status, LoadStatus::Loaded);
  EXPECT_TRUE(r.from_previous);  // reported, not silent
  ASSERT_TRUE(r.error);
  EXPECT_EQ(r.error->kind, CheckpointErrorKind::CrcMismatch);
  EXPECT_EQ(r.checkpoint->state.scans, 1u);
  ASSERT_EQ(r.set_aside.size(), 1u);
  EXPECT_EQ(slurp(r.set_aside[0]), bytes);

  // Both damaged: nothing is used, both are set aside.
  ASSERT_TRUE(store.write(generation_bytes(3)));
  ASSERT_TRUE(store.write(generation_bytes(4)));
  for (const fs::path& p : {store.path(), store.previous_path()}) {
    std::string b = slurp(p);
    b[100] ^= 0x20;
    put(p, b);
  }
  const LoadResult both = store.load(kDefaultGrid);
  EXPECT_EQ(both.status, LoadStatus::Damaged);
  EXPECT_FALSE(both.checkpoint);
  EXPECT_EQ(both.set_aside.size(), 2u);
  EXPECT_EQ(count_starting(store.directory(), "checkpoint.rfmc.prev.damaged-"), 1u);
}

TEST_F(CheckpointStoreTest, ADifferentGeometryIsSetAsideAsIncompatible) {
  ScratchDir dir("store_geometry");
  CheckpointStore store(dir.path());
  ASSERT_TRUE(store.write(generation_bytes(9)));
  slam::TsdGridOptions finer;
  finer.cell_size = 0.015f;
  const LoadResult r = store.load(finer);
  EXPECT_EQ(r.status, LoadStatus::Incompatible);
  ASSERT_TRUE(r.error);
  EXPECT_EQ(r.error->kind, CheckpointErrorKind::GeometryMismatch);
  ASSERT_EQ(r.set_aside.size(), 1u);
  EXPECT_TRUE(r.set_aside[0].filename().string().starts_with("checkpoint.rfmc.incompatible-"));
  EXPECT_EQ(slurp(r.set_aside[0]), generation_bytes(9));
}

TEST_F(CheckpointStoreTest, LeftoverTemporariesAreRemovedNotLoaded) {
  ScratchDir dir("store_temp");
  CheckpointStore store(dir.path());
  ASSERT_TRUE(store.write(generation_bytes(20)));
  // A crash after the temp file was complete but before the rename: a valid, newer checkpoint
  // that was never committed.
  put(store.temporary_path(), generation_bytes(21));
  put(store.previous_path().string() + ".tmp", generation_bytes(19));
  const LoadResult r = store.load(kDefaultGrid);
  ASSERT_EQ(r.status, LoadStatus::Loaded);
  EXPECT_EQ(r.checkpoint->state.scans, 20u);
  EXPECT_EQ(r.removed_temporaries.size(), 2u);
  EXPECT_FALSE(fs::exists(store.temporary_path()));
}

TEST_F(CheckpointStoreTest, WriteErrorsLeaveTheOldCheckpoint) {
  ScratchDir dir("store_error");
  CheckpointStore store(dir.path());
  ASSERT_TRUE(store.write(generation_bytes(1)));
  // The temp file's name is taken by a directory: the write fails, the checkpoint stays.
  fs::create_directories(store.temporary_path() / "x");
  const Expected<WriteReport> w = store.write(generation_bytes(2));
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().kind, CheckpointErrorKind::IoError);
  EXPECT_NE(w.error().message.find("checkpoint.rfmc.tmp"), std::string::npos) << w.error().message;
  EXPECT_EQ(slurp(store.path()), generation_bytes(1));
}

// kill -9 at seeded random moments of a process that writes checkpoints in a loop: each time
// the store loads an intact checkpoint that is exactly one of those written, never older than
// the one loaded after the previous kill.
TEST_F(CheckpointStoreTest, KillDuringWritesLeavesAUsableCheckpoint) {
  ScratchDir dir("store_kill");
  const std::string helper = std::string(REFMAP_BIN_DIR) + "/refmap-checkpoint-torture";
  ASSERT_TRUE(fs::exists(helper)) << helper;
  CheckpointStore store(dir.path());
  std::mt19937 rng(20240505);
  std::uniform_int_distribution<int> delay_us(0, 120'000);
  constexpr int kKills = 40;
  std::uint64_t last = 0;
  bool any = false;
  int left_temporaries = 0, loaded = 0;
  for (int k = 0; k < kKills; ++k) {
    SCOPED_TRACE("kill " + std::to_string(k));
    const std::uint64_t first = static_cast<std::uint64_t>(k + 1) * 1'000'000;
    const std::string dir_arg = dir.path().string();
    const std::string first_arg = std::to_string(first);
    std::vector<char*> argv{const_cast<char*>(helper.c_str()), const_cast<char*>(dir_arg.c_str()),
                            const_cast<char*>(first_arg.c_str()), nullptr};
    // The helper's stdout is a pipe: its first line says it starts writing, and the delay
    // counts from there.
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, ready[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, ready[0]);
    pid_t pid = 0;
    const int spawned = posix_spawn(&pid, helper.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(ready[1]);
    ASSERT_EQ(spawned, 0);
    char line[8] = {};
    const ssize_t got = ::read(ready[0], line, 1);
    ::close(ready[0]);
    ASSERT_EQ(got, 1) << "the helper ended before it started writing";
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the helper ended by itself: status " << status;

    left_temporaries += fs::exists(store.temporary_path()) ? 1 : 0;
    const bool exists = fs::exists(store.path());
    const std::string committed = exists ? slurp(store.path()) : std::string();
    const LoadResult r = store.load(kDefaultGrid);
    if (!exists) {
      // Killed before its first write completed, and no earlier run got that far either.
      ASSERT_FALSE(any);
      EXPECT_EQ(r.status, LoadStatus::None);
      continue;
    }
    ASSERT_EQ(r.status, LoadStatus::Loaded) << (r.error ? r.error->message : "");
    EXPECT_FALSE(r.from_previous);
    const std::uint64_t g = r.checkpoint->state.scans;
    EXPECT_EQ(committed, generation_bytes(g));  // exactly a generation that was written
    EXPECT_GE(g, last);
    EXPECT_LT(g, first + 1'000'000);
    EXPECT_FALSE(fs::exists(store.temporary_path()));
    if (fs::exists(store.previous_path())) {
      EXPECT_TRUE(decode_checkpoint(slurp(store.previous_path()), kDefaultGrid));
    }
    last = g;
    any = true;
    ++loaded;
  }
  EXPECT_GT(loaded, kKills / 2);
  // The kills did land inside writes (a temp file left behind), not only between them.
  EXPECT_GT(left_temporaries, 0);
  std::printf("[ figures  ] %d kills: %d loaded, %d left a temp file behind\n", kKills, loaded,
              left_temporaries);
}

}  // namespace
}  // namespace refmap::persistence
