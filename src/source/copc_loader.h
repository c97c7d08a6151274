// A COPC file (io/copc.h) read as a window's pose moves: the nodes the display shows under
// each new pose (source/copc_view.h select_copc_shown, the rule render reads a still file
// by), loaded on a thread of their own and handed to the frame, which never waits for them.
//
// CopcLoader opens the file (a path, or an http:// or https:// URL read by range requests:
// io/http_file.h) and reads what the display shows at the first pose before open returns, as
// render reads it. request(pose) hands the loader thread the newest pose (poses asked for
// while it works are skipped to the last), set_tolerance a new level-of-detail tolerance
// (the window's [ and ] keys: a new selection under the last pose); the thread walks the hierarchy under it (pages
// read as the walk reaches them), keeps the coarsest of the chosen nodes that fit the budget
// (within_points: level by level from the root, the nearest first; a node kept keeps its
// ancestors, COPC's nodes being additive), decodes those it does not hold in parallel (TBB,
// CopcReader::read; over HTTP only their chunks travel, and the bytes fetched stay with the
// HttpFile, so a node decoded again is not fetched again), and publishes the set: the held
// nodes' points in walk order, in the first set's origin, coloured as one read of them all
// (so the same cloud read_copc_shown reads for that pose, when the budget holds it all). Nodes no longer chosen are dropped
// before new ones are decoded, so the nodes held never exceed the budget.
//
// The budget bounds the decoded points the loader holds: bytes, at the bytes a point of this
// file costs decoded (its columns as CopcReader::read fills them, measured on the first
// set). The set handed over is one more copy of them, the frame's until the next (and, made
// ready by CopcLiveSource for the frame, one more: placed, with its level of detail).
//
// A node that cannot be read (its bytes outside the file, a chunk that does not decode, a
// server that answers no more or whose file changed, a local file cut short or changed
// while it is read: io/file_io.h MappedFile::intact) stops that load: its error, one line
// naming the file, is there to take (take_error), and the set stays the last good one; the
// next request tries again.
#pragma once

#include <array>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "display/display.h"
#include "io/copc.h"
#include "io/file_io.h"
#include "io/http_file.h"
#include "scene/scene.h"
#include "source/copc_view.h"
#include "source/frame_source.h"
#include "splat/splat.h"

namespace px {

struct CopcLoaderOptions {
  FitMode fit = FitMode::Auto;
  Axis up = Axis::Z;  // the file's up axis, turned to y (LAS: z)
  double tolerance_px = 0.125;
  std::uint64_t budget_bytes = std::uint64_t(1024) << 20;  // the decoded points held
};

// One set of nodes, as handed to the frame.
struct CopcSet {
  std::size_t serial = 0;         // sets published so far (1: the first pose's)
  double tolerance_px = 0.0;      // the level-of-detail tolerance it was chosen at
  PointCloud cloud;               // the nodes' points one after the other, file coordinates (not turned), no radii
  std::vector<CopcKey> keys;      // the nodes, in the cloud's order: the walk's
  CopcNodesRead read;             // the same nodes whole, with the cube they are placed by (source/copc_levels.h)
  CopcReadStats stats;            // nodes and points held against the file's; pages read; bytes fetched
  std::size_t nodes_wanted = 0;   // nodes the pose chose, before the budget
  double load_ms = 0.0;           // the walk and the decoding of this set's new nodes
  std::size_t nodes_decoded = 0;  // of them, the nodes decoded for this set (the others were held)
  std::size_t held_points = 0;    // the points the loader held once they were decoded (at most the budget's)
  // The set made ready for the frame on the loader's thread (CopcLoader::set_finish), by
  // recipe number ready_recipe; null: none made (no recipe yet, or it failed).
  std::shared_ptr<const ReadyFrame> ready;
  std::size_t ready_recipe = 0;
};

class CopcLoader {
 public:
  // path: a COPC file or URL; null when the file is not COPC (read it whole). The first set
  // is read here, at the identity pose, and the thread started. Errors: the reader's, one
  // line; a budget that holds not even the root node's points.
  static StatusOr<std::unique_ptr<CopcLoader>> open(const std::string& path, const Display& d, const CopcLoaderOptions& options);
  ~CopcLoader();  // stops the thread (a load under way finishes its decoding first)
  CopcLoader(const CopcLoader&) = delete;
  CopcLoader& operator=(const CopcLoader&) = delete;

  // The pose the next load is for (the camera's motion, splat.h). Returns at once.
  void request(const PointPose& pose);
  // The level-of-detail tolerance (view pixels, as --lod-tolerance) the next loads choose
  // nodes at: a new one is a load under the last pose requested (finer nodes for a smaller
  // tolerance, coarser for a larger), published as a pose's is. Returns at once.
  void set_tolerance(double tolerance_px);
  double tolerance_px() const;
  // The newest set published (never null). Returns at once: the frame swaps it in when it
  // is newer than the one it has.
  std::shared_ptr<const CopcSet> newest() const;
  // The error of the last load that failed since the last call (ok: none).
  Status take_error();
  // Whether the thread has loaded (or failed to load) the newest pose requested.
  bool idle() const;
  // Waits, at most timeout_s, until idle(); whether it is.
  bool wait_idle(double timeout_s) const;
  // Called on the loader's thread on each new set before it is published (the first, read by
  // open, excepted): what the frame would do with it, done here (CopcLiveSource: the set made
  // ready by the frame's recipe). The set's load_ms includes it.
  void set_finish(std::function<void(CopcSet&)> finish);

  const std::string& path() const { return path_; }
  // The file's bounds (its header's), turned so that `up` is y: what the frames are placed by.
  std::pair<std::array<double, 3>, std::array<double, 3>> placement_bounds() const { return bounds_; }
  const Placement& placement() const { return placement_; }
  std::uint64_t budget_bytes() const { return options_.budget_bytes; }
  // The bytes a point of this file holds decoded (the budget's unit).
  double bytes_per_point() const { return bytes_per_point_; }

 private:
  CopcLoader(const Display& d, const CopcLoaderOptions& options) : display_(d), options_(options) {}
  // Loads the set for pose: the new nodes decoded, the set published. Loader thread (or open).
  Status load(const PointPose& pose, double tolerance_px);
  // A local file's bytes still the file's as opened (MappedFile::intact); a remote file's are ours.
  Status intact() const;
  void run();
  struct KeyHash {
    std::size_t operator()(const CopcKey& k) const;
  };

  Display display_;
  CopcLoaderOptions options_;
  std::string path_;
  std::unique_ptr<HttpFile> remote_;
  std::optional<MappedFile> local_;
  std::optional<CopcReader> reader_;
  std::pair<std::array<double, 3>, std::array<double, 3>> bounds_;
  Placement placement_;
  double bytes_per_point_ = 0.0;
  std::array<double, 3> origin_{};  // the first set's (its first point)
  // The nodes held, decoded (loader thread only).
  std::unordered_map<CopcKey, std::shared_ptr<const PointCloud>, KeyHash> held_;
  std::size_t published_ = 0;

  mutable std::mutex mutex_;
  mutable std::condition_variable wake_, done_;
  std::shared_ptr<const CopcSet> newest_;
  std::function<void(CopcSet&)> finish_;
  std::optional<PointPose> pending_;  // requested, not yet taken by the thread
  PointPose last_pose_;               // the last requested (a new tolerance loads under it)
  double tolerance_px_ = 0.0;         // the next load's (options_.tolerance_px at open)
  bool busy_ = false, stop_ = false;
  Status error_ = ok_status();
  std::thread thread_;
};

// A still COPC file for a window (FrameSource::posed): each load is the loader's newest set,
// coloured by the policy; placed by the file's bounds; updated() when the loader has a newer
// set than the last load's; a load that failed is a notice (take_notice). Once told a recipe
// (prepare_ahead), each new set is made ready by it on the loader's thread (make_ready_frame:
// placed, radii, level of detail), and take_ready hands it to the frame.
class CopcLiveSource final : public FrameSource {
 public:
  CopcLiveSource(std::unique_ptr<CopcLoader> loader, const ColorPolicy& policy);
  ~CopcLiveSource() override;  // the loader (its thread) first: it reads the recipe
  std::size_t frame_count() const override { return 0; }
  bool animated() const override { return false; }
  std::string describe() const override { return loader_->path(); }
  StatusOr<PointCloud> load(std::size_t f, StageTimer& timer) override;
  std::optional<CopcReadStats> copc_read() const override;
  const CopcNodesRead* copc_nodes() const override { return loaded_ ? &loaded_->read : nullptr; }
  std::optional<std::pair<std::array<double, 3>, std::array<double, 3>>> placement_bounds() const override {
    return loader_->placement_bounds();
  }
  void posed(const PointPose& pose) override { loader_->request(pose); }
  bool updated() const override;
  void prepare_ahead(const FrameRecipe& recipe) override;
  std::shared_ptr<const ReadyFrame> take_ready() override;
  std::string take_notice() override;
  CopcLoader& loader() { return *loader_; }
  // The set the last load took (null before the first).
  const std::shared_ptr<const CopcSet>& loaded() const { return loaded_; }

 private:
  void make_ready(CopcSet& set);  // the loader's thread

  std::unique_ptr<CopcLoader> loader_;
  std::shared_ptr<const CopcSet> loaded_;
  std::mutex recipe_mutex_;
  std::optional<FrameRecipe> recipe_;
  std::size_t recipe_serial_ = 0;
};

// The bytes a cloud's columns hold.
std::size_t cloud_bytes(const PointCloud& cloud);

}  // namespace px
