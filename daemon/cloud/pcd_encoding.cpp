#include "daemon/cloud/pcd_encoding.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/register_point_struct.h>

namespace refmap::daemon::cloud {
namespace {

// The same layout as CloudPoint, registered with PCL so its conversions know the fields. No
// PCL_ADD_POINT4D: that would pad x y z to 16 bytes, and the file would carry the padding.
struct PcdPoint {
  float x, y, z, intensity;
  std::uint32_t label;
};

}  // namespace
}  // namespace refmap::daemon::cloud

POINT_CLOUD_REGISTER_POINT_STRUCT(refmap::daemon::cloud::PcdPoint,
                                  (float, x, x)(float, y, y)(float, z, z)(float, intensity, intensity)(
                                      std::uint32_t, label, label))

namespace refmap::daemon::cloud {

std::string encode_pcd_binary(std::span<const CloudPoint> points) {
  pcl::PointCloud<PcdPoint> cloud;
  cloud.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const CloudPoint& p = points[i];
    cloud[i] = PcdPoint{p.x, p.y, p.z, p.intensity, p.label};
  }
  cloud.width = static_cast<std::uint32_t>(points.size());
  cloud.height = 1;
  cloud.is_dense = false;  // voxel centres are finite, but a sweep may hold NaN slots upstream
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(cloud, blob);
  // What PCDWriter::writeBinary(file, PCLPointCloud2) writes, without the file: PCL's binary
  // header, the DATA line writeBinary adds to it, then the packed points.
  pcl::PCDWriter writer;
  std::string out = writer.generateHeaderBinary(blob, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity());
  out += "DATA binary\n";
  out.append(reinterpret_cast<const char*>(blob.data.data()), blob.data.size());
  return out;
}

}  // namespace refmap::daemon::cloud
