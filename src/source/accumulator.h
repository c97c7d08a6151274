// What recent frames saw, kept in a sparse voxel grid (--accumulate SECONDS): a LiDAR stream
// arrives as sweeps that each see part of the scene, and the panel shows the scene built so
// far. An OpenVDB tree maps each voxel to the mean of the points the newest frame that saw it
// put there (position, colour, radius), and when it was seen. A voxel no frame has seen for
// `seconds` is dropped, and at most `max_voxels` are kept (the oldest go first), so memory
// stays bounded however long the stream runs.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "core/point_cloud.h"

namespace px {

struct AccumulateOptions {
  double seconds = 0;                        // a voxel unseen for longer is dropped
  float cell = 0;  // voxel edge in display metres; 0: the display's finest useful cell or the points' spacing (FramePlacer)
  std::size_t max_voxels = std::size_t(4) << 20;  // about 250 MB at most (voxels, tree and output)
};

struct AccumulatorStats {
  std::size_t voxels = 0;                 // alive now
  std::uint64_t frames = 0;               // frames added
  std::uint64_t expired = 0, evicted = 0;  // dropped for age, and to stay within max_voxels
  std::size_t memory_bytes = 0;           // the grid's tree and the voxels' records
  float cell = 0;
};

class VoxelAccumulator {
 public:
  VoxelAccumulator(float cell, double seconds, std::size_t max_voxels);
  ~VoxelAccumulator();
  VoxelAccumulator(const VoxelAccumulator&) = delete;
  VoxelAccumulator& operator=(const VoxelAccumulator&) = delete;

  // Adds a frame seen at time_s (seconds, any epoch, not decreasing): each voxel it touches
  // takes the mean of this frame's points in it; then voxels older than `seconds` are dropped.
  // The cloud needs colour and radius (a FrameSource's frames have them).
  void add(const PointCloud& frame, double time_s);
  // The voxels alive, one point each at the mean position, with the mean colour and a radius
  // of max(kLodRadiusPerCell x cell, the mean radius): what a level of detail makes of a cell.
  void extract(PointCloud& out) const;
  AccumulatorStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace px
