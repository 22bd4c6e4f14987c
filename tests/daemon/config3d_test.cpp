// The 3D keys of the configuration (issue 7): lists ([x, y, z], model numbers), the groups that
// land in Pipeline3dOptions and DynamixelOptions, and the checks between keys.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "daemon/config.hpp"
#include "tests/daemon/config_error.hpp"

namespace refmap::daemon {
namespace {

using ::testing::HasSubstr;
using PostFilter3dOptionsDefaults = pipeline::postfilter3d::PostFilter3dOptions;

using refmap::testing::parse_error;

TEST(Config3dTest, ThreeDIsOffByDefaultAndItsDefaultsAreTheStructs) {
  const Config c;
  EXPECT_FALSE(c.rig_enabled);
  EXPECT_EQ(config_value(c, "rig.mount"), "[0, 0, 0.5]");
  EXPECT_EQ(config_value(c, "motor.models"), "[1000, 1010, 1020, 1030]");
  EXPECT_EQ(config_value(c, "rig.angle_source"), "motor");
  EXPECT_EQ(config_value(c, "map3d.prob_hit"), "0.8");  // appendix A.6
  EXPECT_EQ(config_value(c, "motor.rpm"), "10");         // appendix A.2
}

TEST(Config3dTest, ListsAreYamlSequencesAndSetTakesTheirFlowForm) {
  const Config c = parse_config(
      "rig:\n  enabled: true\n  mount: [0.1, -0.2, 0.6]\n  optical_offset: [0, 0.05, 0]\n"
      "motor:\n  models: [1020]\npipeline3d:\n  fixed_pose: [1, 2, 0.5]\n",
      "test.yaml");
  EXPECT_TRUE(c.rig_enabled);
  EXPECT_EQ(c.pipeline3d.rig.mount, Eigen::Vector3d(0.1, -0.2, 0.6));
  EXPECT_EQ(c.pipeline3d.rig.optical_offset, Eigen::Vector3d(0, 0.05, 0));
  EXPECT_EQ(c.motor.models, std::vector<std::uint16_t>{1020});
  EXPECT_EQ(c.pipeline3d.fixed_pose.y, 2.0);
  Config d = c;
  apply_override(d, "motor.models", "[]");
  EXPECT_TRUE(d.motor.models.empty());
  apply_override(d, "rig.mount", "0, 0, 0.7");
  EXPECT_EQ(d.pipeline3d.rig.mount.z(), 0.7);
  // The dump writes flow sequences that read back as the same values.
  EXPECT_EQ(dump_config(parse_config(dump_config(d), "dump")), dump_config(d));
}

TEST(Config3dTest, KeysLandInTheComponentsOptions) {
  Config c;
  apply_override(c, "prefilter3d.outlier_min_neighbours", "10");
  apply_override(c, "postfilter3d.max_sweeps", "50");
  apply_override(c, "postfilter3d.icp_max_fitness", "0.2");
  apply_override(c, "sweep.max_lines", "240");
  apply_override(c, "map3d.resolution_m", "0.05");
  apply_override(c, "motor.bus_watchdog_ms", "2000");
  apply_override(c, "rig.angle_source", "constant_rate");
  apply_override(c, "rig.rpm", "-5");
  EXPECT_EQ(c.pipeline3d.prefilter.outlier_min_neighbours, 10);
  EXPECT_EQ(c.pipeline3d.postfilter_options.max_sweeps, 50);
  EXPECT_EQ(c.pipeline3d.postfilter_options.classify.icp_max_fitness, 0.2f);
  EXPECT_EQ(c.pipeline3d.sweep.max_lines, 240);
  EXPECT_EQ(c.pipeline3d.map.resolution_m, 0.05);
  EXPECT_EQ(c.motor.bus_watchdog, std::chrono::milliseconds(2000));
  EXPECT_EQ(c.pipeline3d.angle_source, pipeline::RigAngleSource::ConstantRate);
  EXPECT_EQ(c.pipeline3d.constant_rpm, -5.0);
  EXPECT_TRUE(c.pipeline3d.validate().empty()) << c.pipeline3d.validate();
}

// The Post-Filter's merge_angle_rad, merge_gap_m and max_objects are its own (across sweeps);
// the classification's fields of the same names have keys of their own under classify.
TEST(Config3dTest, TheClassificationsMergeFieldsHaveTheirOwnKeys) {
  const Config defaults;
  EXPECT_EQ(config_value(defaults, "postfilter3d.classify.max_objects"), "16");  // the Pre-Filter's default
  EXPECT_EQ(config_value(defaults, "postfilter3d.max_objects"), "32");
  const Config c = parse_config(
      "postfilter3d:\n  merge_gap_m: 0.3\n  max_objects: 40\n"
      "  classify:\n    merge_angle_rad: 0.1\n    merge_gap_m: 0.2\n    max_objects: 8\n",
      "test.yaml");
  const auto& pf = c.pipeline3d.postfilter_options;
  EXPECT_EQ(pf.classify.merge_angle_rad, 0.1f);
  EXPECT_EQ(pf.classify.merge_gap_m, 0.2f);
  EXPECT_EQ(pf.classify.max_objects, 8);
  EXPECT_EQ(pf.merge_gap_m, 0.3f);  // the across-sweeps fields are untouched by classify.*
  EXPECT_EQ(pf.max_objects, 40);
  EXPECT_EQ(pf.merge_angle_rad, PostFilter3dOptionsDefaults().merge_angle_rad);
  EXPECT_EQ(c.pipeline3d.prefilter.max_objects, 16);  // nor is the Pre-Filter's
  Config d = c;
  apply_override(d, "postfilter3d.classify.max_objects", "12");
  EXPECT_EQ(d.pipeline3d.postfilter_options.classify.max_objects, 12);
  EXPECT_EQ(dump_config(parse_config(dump_config(d), "dump")), dump_config(d));
  EXPECT_EQ(parse_error("postfilter3d:\n  classify:\n    max_objects: 0\n"),
            "test.yaml: postfilter3d.classify.max_objects = 0: must be an integer in [1, 1024]");
  EXPECT_THAT(parse_error("postfilter3d:\n  classify:\n    merge_gap_m: -1\n"),
              HasSubstr("postfilter3d.classify.merge_gap_m = -1: must be in [0, 10]"));
}

TEST(Config3dTest, BadValuesAreOneLineNamingTheKey) {
  EXPECT_EQ(parse_error("rig:\n  mount: 0.5\n"), "test.yaml: rig.mount = 0.5: must be a list of three numbers [x, y, z]");
  EXPECT_THAT(parse_error("rig:\n  mount: [\"0\", 0, 0.5]\n"), HasSubstr("rig.mount: must be a list of three numbers"));
  EXPECT_THAT(parse_error("rig:\n  mount: [0, 0]\n"), HasSubstr("rig.mount = [0, 0]: must be a list of three numbers"));
  EXPECT_THAT(parse_error("motor:\n  models: [1020, 70000]\n"), HasSubstr("motor.models = [1020, 70000]: must be a list of integers in [0, 65535]"));
  EXPECT_EQ(parse_error("motor:\n  baud: 38400\n"),
            "test.yaml: motor.baud = 38400: must be one of 9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000");
  EXPECT_EQ(parse_error("motor:\n  backoff_initial_ms: 3000\n"),
            "test.yaml: motor.backoff_max_ms = 2000: must be >= motor.backoff_initial_ms (3000)");
  EXPECT_EQ(parse_error("pipeline3d:\n  live_scan_backlog: 64\n"),
            "test.yaml: pipeline3d.queue_capacity = 64: must be > pipeline3d.live_scan_backlog (64)");
  EXPECT_EQ(parse_error("rig:\n  angle_source: constant_rate\n  rpm: 0\n"),
            "test.yaml: rig.rpm = 0: must not be 0 with rig.angle_source constant_rate");
  EXPECT_THAT(parse_error("prefilter3d:\n  range_max_m: 0.1\n"), HasSubstr("prefilter3d.range_min_m"));
  EXPECT_THAT(parse_error("sweep:\n  max_lines: 0\n"), HasSubstr("sweep.max_lines = 0: must be an integer in [1, 4000]"));
  EXPECT_THAT(parse_error("postfilter3d:\n  treshold: 1\n"), HasSubstr("unknown key 'postfilter3d.treshold'"));
}

TEST(Config3dTest, ReplayNeedsTheConstantRateAngle) {
  EXPECT_EQ(parse_error("mode: replay\nrig:\n  enabled: true\n"),
            "test.yaml: rig.angle_source = motor: mode replay has no motor readings (use constant_rate)");
  EXPECT_EQ(parse_error("mode: replay\nrig:\n  enabled: true\n  angle_source: constant_rate\n"), "");
  EXPECT_EQ(parse_error("mode: replay\n"), "");  // 3D off: the motor's default does not matter
}

}  // namespace
}  // namespace refmap::daemon
