// encode_pcd_binary's bytes, read back by PCL's PCDReader (not by our code): the header PCL
// parses, the fields and every value.
#include "daemon/cloud/pcd_encoding.hpp"

#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

namespace refmap::daemon::cloud {
namespace {

namespace fs = std::filesystem;

class PcdEncoding : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = fs::temp_directory_path() / ("refmap-pcd-" + std::to_string(::getpid()) + "-" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".pcd");
  }
  void TearDown() override { fs::remove(path_); }

  // Writes the bytes and lets PCL read them; false when PCL refuses the file.
  bool read_back(const std::string& bytes, pcl::PCLPointCloud2& out) {
    std::ofstream(path_, std::ios::binary) << bytes;
    pcl::PCDReader reader;
    return reader.read(path_.string(), out) == 0;
  }
  fs::path path_;
};

TEST_F(PcdEncoding, PclReadsEveryPointAndField) {
  // Values with exact float representations, including a negative and a large label.
  const std::vector<CloudPoint> points = {
      {1.0f, 2.0f, 3.0f, 1000.0f, 1}, {-0.5f, 0.25f, 2.5f, 0.0f, 0}, {6.0f, -5.0f, 0.125f, 65535.0f, 4000000000u}};
  const std::string bytes = encode_pcd_binary(points);
  EXPECT_EQ(bytes.rfind("# .PCD v0.7", 0), 0u) << bytes.substr(0, 40);
  EXPECT_NE(bytes.find("\nPOINTS 3\n"), std::string::npos);
  EXPECT_NE(bytes.find("\nDATA binary\n"), std::string::npos);

  pcl::PCLPointCloud2 blob;
  ASSERT_TRUE(read_back(bytes, blob));
  EXPECT_EQ(blob.width, 3u);
  EXPECT_EQ(blob.height, 1u);
  std::vector<std::string> names;
  for (const auto& f : blob.fields) names.push_back(f.name);
  EXPECT_EQ(names, (std::vector<std::string>{"x", "y", "z", "intensity", "label"}));
  EXPECT_EQ(blob.fields[4].datatype, pcl::PCLPointField::UINT32);

  pcl::PointCloud<pcl::PointXYZI> xyzi;
  pcl::fromPCLPointCloud2(blob, xyzi);
  pcl::PointCloud<pcl::PointXYZL> xyzl;
  pcl::fromPCLPointCloud2(blob, xyzl);
  ASSERT_EQ(xyzi.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(xyzi[i].x, points[i].x) << i;
    EXPECT_EQ(xyzi[i].y, points[i].y) << i;
    EXPECT_EQ(xyzi[i].z, points[i].z) << i;
    EXPECT_EQ(xyzi[i].intensity, points[i].intensity) << i;
    EXPECT_EQ(xyzl[i].label, points[i].label) << i;
  }
}

TEST_F(PcdEncoding, AnEmptyCloudIsAValidFileOfNoPoints) {
  const std::string bytes = encode_pcd_binary({});
  EXPECT_NE(bytes.find("\nPOINTS 0\n"), std::string::npos);
  EXPECT_EQ(bytes.substr(bytes.size() - 12), "DATA binary\n");
}

TEST_F(PcdEncoding, ALargeCloudKeepsItsSizeAndOrder) {
  std::vector<CloudPoint> points(100000);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float f = static_cast<float>(i);
    points[i] = {f * 0.01f, -f, 0.5f, f, static_cast<std::uint32_t>(i % 4)};
  }
  const std::string bytes = encode_pcd_binary(points);
  pcl::PCLPointCloud2 blob;
  ASSERT_TRUE(read_back(bytes, blob));
  pcl::PointCloud<pcl::PointXYZL> cloud;
  pcl::fromPCLPointCloud2(blob, cloud);
  ASSERT_EQ(cloud.size(), points.size());
  EXPECT_EQ(cloud[54321].y, -54321.0f);
  EXPECT_EQ(cloud[54321].label, 54321u % 4);
}

}  // namespace
}  // namespace refmap::daemon::cloud
