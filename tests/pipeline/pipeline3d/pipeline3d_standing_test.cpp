// A robot standing in front of two mirrors (issue 15), live: room-mirror-3d rendered by the real
// simulator from the end pose of its path, where the robot stood for minutes. The
// Post-Filter runs when the robot has stopped, the history keeps no copies of the same view, and
// the sweeps after the run map nothing of what the mirrors show: the phantom voxels (outside the
// 6 x 5 x 2.6 m room, the scene's ground truth) stay as the run left them.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "pipeline/pipeline3d/pipeline3d.hpp"
#include "sim_scans.hpp"

namespace refmap::pipeline {
namespace {

constexpr int kScansPerSweep = 120;  // 10 rpm at 40 Hz: a half turn

bool outside_room(const Eigen::Vector3f& v) {
  return v.x() > 6.05f || v.x() < -0.05f || v.y() > 5.05f || v.y() < -0.05f || v.z() < -0.05f ||
         v.z() > 2.65f;
}

template <typename Done>
bool wait_for(Done done) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

class StandingInFrontOfMirrors : public ::testing::Test {
 protected:
  StandingInFrontOfMirrors()
      : sim_(testing::scene_with_trajectory(
            "room-mirror-3d",
            "trajectory:\n  poses:\n    - [0, 3.8, 2.5, 0]\n    - [600, 3.8, 2.5, 0]\n")) {
    options_.rig = testing::extrinsics_of(sim_.scene());
    options_.angle_source = RigAngleSource::ConstantRate;
    options_.constant_rpm = sim_.scene().rig.rpm;
    options_.constant_start_angle_rad = sim_.scene().rig.start_angle;
    options_.localisation = Localisation::Fixed;
    options_.fixed_pose = {3.8, 2.5, 0.0};
    options_.overload = OverloadPolicy::DropOldest;  // live: runs before finish()
  }

  // Feeds one half turn (and the scan that closes it) at a pace the stages keep up with, waits
  // for its snapshot, and returns that snapshot's phantom voxels.
  std::size_t feed_sweep(Pipeline3d& pipe, int sweep) {
    const int first = sweep == 0 ? 0 : sweep * kScansPerSweep + 1;
    const int last = (sweep + 1) * kScansPerSweep + 1;
    pipe.request_map_parts(kMap3dOccupied);  // for the next publication: this sweep's
    for (int k = first; k < last; k += 8) {
      EXPECT_TRUE(wait_for([&] { return pipe.stats().scan_queue_depth < 16; }));
      sim_.feed(pipe, k, std::min(k + 8, last));
    }
    EXPECT_TRUE(wait_for([&] {
      const auto snap = pipe.snapshot();
      return snap && snap->sweeps == static_cast<std::uint64_t>(sweep + 1) &&
             snap->fresh(kMap3dOccupied);
    })) << "sweep "
        << sweep;
    const auto snap = pipe.snapshot();
    return static_cast<std::size_t>(
        std::count_if(snap->occupied.value->begin(), snap->occupied.value->end(), outside_room));
  }

  testing::SimScans sim_;
  Pipeline3dOptions options_;
};

TEST_F(StandingInFrontOfMirrors, ThePhantomsTheStopRunErasedDoNotComeBack) {
  Pipeline3d pipe(options_, nullptr, nullptr, nullptr);
  feed_sweep(pipe, 0);
  const std::size_t before_run = feed_sweep(pipe, 1);
  EXPECT_EQ(pipe.stats().postfilter_runs, 0u) << "both halves of the turn are new viewpoints";
  const std::size_t after_run = feed_sweep(pipe, 2);  // from where sweep 0 was: the robot stopped
  EXPECT_EQ(pipe.stats().stop_runs, 1u);
  EXPECT_EQ(pipe.stats().postfilter_runs, 1u);
  std::size_t standing = after_run;
  for (int sweep = 3; sweep < 7; ++sweep) standing = std::max(standing, feed_sweep(pipe, sweep));
  const Pipeline3dStats st = pipe.stats();
  RecordProperty("phantoms_before_run", static_cast<int>(before_run));
  RecordProperty("phantoms_after_run", static_cast<int>(after_run));
  RecordProperty("phantoms_standing_max", static_cast<int>(standing));
  RecordProperty("known_mirror_echoes", static_cast<int>(st.known_mirror_echoes));
  EXPECT_EQ(st.scans_dropped, 0u);
  EXPECT_EQ(st.sweeps_dropped, 0u);
  // One run per stop, and one per new surface (the stop's own sweep may be both).
  EXPECT_LE(st.postfilter_runs, 1u + st.evidence_sweeps);
  // Sweeps 2-6 show the views of sweeps 0 and 1; one may be kept for a surface the views kept
  // had not shown (evidence_sweeps), each such surface once.
  EXPECT_EQ(st.sweeps_not_kept + st.evidence_sweeps, 5u);
  EXPECT_LE(st.evidence_sweeps, 2u);
  // Both mirrors are known after the run: the Pre-Filter misses some of their echoes in every
  // half turn, and those are held back now instead of mapped.
  EXPECT_GT(st.known_mirror_echoes, 0u);
  std::size_t mirrors = 0;
  for (const Object3dInfo& o : pipe.snapshot()->objects) mirrors += o.kind == "mirror" ? 1 : 0;
  EXPECT_EQ(mirrors, 2u);
  // The run erases most of what the mirrors showed; the later sweeps add none of it back.
  EXPECT_LT(after_run * 2, before_run) << after_run << " of " << before_run;
  EXPECT_LE(standing, after_run + after_run / 20 + 5) << "the phantoms grew back while standing";
  const std::size_t history = st.history_bytes;
  pipe.finish();
  EXPECT_EQ(pipe.stats().history_bytes, history) << "nothing stored while standing";
}

}  // namespace
}  // namespace refmap::pipeline
