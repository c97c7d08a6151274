#include "source/accumulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>

#include "lod/lod.h"

namespace px {
namespace {

namespace vdb = openvdb;

// One voxel's record: sums over the newest frame that saw it.
struct Voxel {
  float x = 0, y = 0, z = 0, radius = 0;
  std::uint32_t r = 0, g = 0, b = 0, n = 0;
  double seen = 0;          // that frame's time
  std::uint64_t frame = 0;  // and number (1, 2, ...); 0: a free record
  vdb::Coord ijk;
};

// Coordinates beyond this many cells from the origin cannot be indexed (OpenVDB's are int32).
constexpr double kMaxIndex = double(1 << 30);

}  // namespace

struct VoxelAccumulator::Impl {
  float cell;
  double seconds;
  std::size_t max_voxels;
  vdb::Int32Grid::Ptr grid;  // voxel -> its record's index; inactive: none
  std::vector<Voxel> voxels;
  std::vector<std::int32_t> free;
  std::size_t alive = 0, removed_since_prune = 0;
  AccumulatorStats stats;

  void remove(std::int32_t s, vdb::Int32Grid::Accessor& acc) {
    Voxel& v = voxels[std::size_t(s)];
    acc.setValueOff(v.ijk, -1);
    v.frame = 0;
    free.push_back(s);
    --alive;
    ++removed_since_prune;
  }
};

VoxelAccumulator::VoxelAccumulator(float cell, double seconds, std::size_t max_voxels) : impl_(std::make_unique<Impl>()) {
  static std::once_flag once;
  std::call_once(once, [] { vdb::initialize(); });
  impl_->cell = cell;
  impl_->seconds = seconds;
  impl_->max_voxels = std::max<std::size_t>(max_voxels, 1);
  impl_->grid = vdb::Int32Grid::create(-1);
  impl_->stats.cell = cell;
}

VoxelAccumulator::~VoxelAccumulator() = default;

void VoxelAccumulator::add(const PointCloud& frame, double time_s) {
  Impl& m = *impl_;
  const std::uint64_t number = ++m.stats.frames;
  vdb::Int32Grid::Accessor acc = m.grid->getAccessor();
  const double inv = 1.0 / double(m.cell);
  const bool color = frame.color.size() == frame.size(), radius = frame.radius.size() == frame.size();
  for (std::size_t i = 0; i < frame.size(); ++i) {
    const double fx = std::floor((frame.origin[0] + frame.x[i]) * inv), fy = std::floor((frame.origin[1] + frame.y[i]) * inv),
                 fz = std::floor((frame.origin[2] + frame.z[i]) * inv);
    if (!(std::abs(fx) < kMaxIndex && std::abs(fy) < kMaxIndex && std::abs(fz) < kMaxIndex)) continue;
    const vdb::Coord ijk{static_cast<vdb::Int32>(fx), static_cast<vdb::Int32>(fy), static_cast<vdb::Int32>(fz)};
    std::int32_t s = -1;
    if (!acc.probeValue(ijk, s)) {
      if (!m.free.empty()) {
        s = m.free.back();
        m.free.pop_back();
      } else {
        s = std::int32_t(m.voxels.size());
        m.voxels.emplace_back();
      }
      acc.setValue(ijk, s);
      m.voxels[std::size_t(s)].ijk = ijk;
      m.voxels[std::size_t(s)].frame = 0;
      ++m.alive;
    }
    Voxel& v = m.voxels[std::size_t(s)];
    if (v.frame != number) {  // the newest frame to see a voxel replaces what older ones put there
      const vdb::Coord keep = v.ijk;
      v = Voxel{};
      v.ijk = keep;
      v.frame = number;
      v.seen = time_s;
    }
    v.x += float(frame.origin[0] + frame.x[i]);
    v.y += float(frame.origin[1] + frame.y[i]);
    v.z += float(frame.origin[2] + frame.z[i]);
    v.radius += radius ? frame.radius[i] : 0.0f;
    const Rgba8 c = color ? frame.color[i] : pack_rgba(255, 255, 255);
    v.r += red(c);
    v.g += green(c);
    v.b += blue(c);
    ++v.n;
  }
  // Age, then size.
  const double oldest = time_s - m.seconds;
  for (std::size_t s = 0; s < m.voxels.size(); ++s)
    if (m.voxels[s].frame != 0 && m.voxels[s].seen < oldest) {
      m.remove(std::int32_t(s), acc);
      ++m.stats.expired;
    }
  if (m.alive > m.max_voxels) {
    std::vector<std::int32_t> order;
    order.reserve(m.alive);
    for (std::size_t s = 0; s < m.voxels.size(); ++s)
      if (m.voxels[s].frame != 0) order.push_back(std::int32_t(s));
    // The newest max_voxels stay (by frame number: one frame's voxels share a time).
    const auto newer = [&](std::int32_t a, std::int32_t b) { return m.voxels[std::size_t(a)].frame > m.voxels[std::size_t(b)].frame; };
    std::nth_element(order.begin(), order.begin() + std::ptrdiff_t(m.max_voxels), order.end(), newer);
    for (auto it = order.begin() + std::ptrdiff_t(m.max_voxels); it != order.end(); ++it) {
      m.remove(*it, acc);
      ++m.stats.evicted;
    }
  }
  // Leaves whose voxels all went are freed once a quarter of the grid has gone since the
  // last time; the records' vector keeps its largest size (reused through the free list).
  if (m.removed_since_prune > m.alive / 4 + 1024) {
    vdb::tools::pruneInactive(m.grid->tree());
    m.removed_since_prune = 0;
  }
}

void VoxelAccumulator::extract(PointCloud& out) const {
  const Impl& m = *impl_;
  out.origin = {0, 0, 0};
  for (auto* v : {&out.x, &out.y, &out.z, &out.radius}) v->clear();
  out.color.clear();
  clear_file_columns(out);  // a voxel is many points: their classes, returns and times are not kept
  out.reserve(m.alive);
  out.color.reserve(m.alive);
  out.radius.reserve(m.alive);
  const float min_radius = kLodRadiusPerCell * m.cell;
  for (const Voxel& v : m.voxels) {
    if (v.frame == 0) continue;
    const float inv = 1.0f / float(v.n);
    out.push(v.x * inv, v.y * inv, v.z * inv);
    const auto mean = [&](std::uint32_t sum) { return std::uint8_t((sum + v.n / 2) / v.n); };
    out.color.push_back(pack_rgba(mean(v.r), mean(v.g), mean(v.b)));
    out.radius.push_back(std::max(min_radius, v.radius * inv));
  }
}

AccumulatorStats VoxelAccumulator::stats() const {
  AccumulatorStats s = impl_->stats;
  s.voxels = impl_->alive;
  s.memory_bytes = impl_->grid->tree().memUsage() + impl_->voxels.capacity() * sizeof(Voxel) +
                   impl_->free.capacity() * sizeof(std::int32_t);
  return s;
}

}  // namespace px
