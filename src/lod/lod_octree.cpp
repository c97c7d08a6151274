// The LOD's point order from PCL's octree: the only file of the LOD builder that sees PCL.
#include <pcl/octree/octree_pointcloud_pointvector.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "lod/lod_internal.h"

namespace px::lod_detail {

Ordered order_by_octree(const PointCloud& cloud, const Grid& g) {
  auto pcl_cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl_cloud->resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) (*pcl_cloud)[i] = pcl::PointXYZ(cloud.x[i], cloud.y[i], cloud.z[i]);
  pcl::octree::OctreePointCloudPointVector<pcl::PointXYZ> octree(g.cell());
  octree.setInputCloud(pcl_cloud);
  // The cube exactly (side = 2^B cells): PCL then keeps it, depth B, unshifted.
  octree.defineBoundingBox(g.min[0], g.min[1], g.min[2], g.min[0] + g.side, g.min[1] + g.side, g.min[2] + g.side);
  octree.addPointsFromInputCloud();
  Ordered out;
  out.index.reserve(cloud.size());
  out.code.reserve(cloud.size());
  // Depth-first leaf order visits children 0..7 (x bit above y above z): Morton order.
  for (auto it = octree.leaf_depth_begin(); it != octree.leaf_depth_end(); ++it) {
    const pcl::octree::OctreeKey& key = it.getCurrentOctreeKey();
    const std::uint64_t code = morton(key.x, key.y, key.z);
    for (const auto i : it.getLeafContainer().getPointIndicesVector()) {
      out.index.push_back(std::uint32_t(i));
      out.code.push_back(code);
    }
  }
  return out;
}

}  // namespace px::lod_detail
