// Serving a stream (`parallax serve`): each frame of a FramePlacer (frames placed in the
// display; a still file turned, a sequence looping, the default scene animating) encoded
// (frame_codec.h: split into chunks encoded in parallel, a version 3 message each; or, with
// chunk_points 0, one version 1 Draco message) and published, paced to a frame rate.
//
// A pipeline of two stages on two threads: while frame f is encoded and sent (each chunk's
// message as soon as that chunk is encoded, the chunks in parallel), frame f + 1 is made
// (the source, the display-aware level of detail, the split into chunks) into the other of
// two slots, so at most one made frame waits (a queue of one) and the slots' memory is kept
// from frame to frame. Frame f's send time is when its first chunk goes out.
//
// Display-aware: with a display, only the level of detail that display can show is sent:
// the voxel level whose cells are finest_useful_cell (lod/lod_view.h, the coarsest level
// every view would choose at the scene's nearest point) and positions quantized to
// `cell_fraction` of that cell, so the bytes follow what the panel shows, not what the
// scanner captured.
//
// Pre-encoded: a sequence recorded once (`serve --record DIR`) and served later (`serve --input
// DIR --pre-encoded`) as the bytes of its files under fresh headers, nothing decoded or
// encoded: the server's cost per frame becomes reading a file and a CRC, and the client
// decodes what it would have got live. A chunked frame (version 3; a version 2 recording is
// served as version 2) is recorded as DIR/frame_NNNNNN.pxf, its chunk messages as sent, one
// after another (each says its own length: header_bytes + payload_bytes); a version 1 frame
// (`--chunk-points 0`) as DIR/frame_NNNNNN.drc, its Draco payload.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "display/display.h"
#include "lod/lod.h"
#include "source/frame_source.h"
#include "stream/frame_codec.h"
#include "stream/publisher.h"

namespace px {

struct DisplayAware {
  Display display;
  double tolerance_px = kLodTolerancePx;  // the renderer's default level-of-detail tolerance
  double cell_fraction = 0.25;  // quantization step, in cells
};

// `serve --chunk-points auto` (the default): the chunk size for frames placed on `d`.
// kWallChunkPoints where d is a tile of a wall (display.h Tile: any tile names the wall, and
// serve places the frames for the wall), so that each panel can drop the chunks outside its
// tile (chunk_cull.h: FrameEncoding's 65,536-point chunks of a frame spanning the wall all
// reach into every tile, docs/streaming.md); FrameEncoding's default otherwise.
inline constexpr std::size_t kWallChunkPoints = 4096;
std::size_t auto_chunk_points(const Display& d);

struct ServeOptions {
  std::size_t frames = 0;  // 0: until stopped
  double fps = 30;         // 0: as fast as frames are made
  FrameEncoding encoding;  // quant_bits is replaced by the display-aware one when there is one
  std::optional<DisplayAware> display_aware;
};

// After every frame sent.
struct ServeProgress {
  std::size_t sent = 0;
  double seconds = 0;             // since the first frame
  std::size_t points = 0;         // the last frame's points in the display (made)
  std::size_t points_sent = 0;    // and as sent (fewer with a display-aware level)
  std::size_t message_bytes = 0;  // the last frame's messages, headers included
  std::size_t payload_bytes = 0;  // and their payloads
  std::size_t chunks = 0;         // the last frame's messages
  int quant_bits = 0;             // the last frame's
  // The last frame's: source, level of detail, split into chunks, encode (quantising included).
  double make_ms = 0, reduce_ms = 0, split_ms = 0, encode_ms = 0;
  double bytes_per_point() const { return points_sent ? double(payload_bytes) / double(points_sent) : 0; }
};

// Every frame's figures of a run, in the order sent, for its medians (serve's summary).
struct ServeTally {
  std::vector<double> points, points_sent, make_ms, reduce_ms, split_ms, encode_ms;
  void add(const ServeProgress& p) {
    for (auto [column, v] : {std::pair{&points, double(p.points)}, std::pair{&points_sent, double(p.points_sent)},
                             std::pair{&make_ms, p.make_ms}, std::pair{&reduce_ms, p.reduce_ms}, std::pair{&split_ms, p.split_ms},
                             std::pair{&encode_ms, p.encode_ms}})
      column->push_back(v);
  }
};

// The level of detail a display can show of a placed cloud, and the quantization bits for a
// step of cell_fraction of its cell over the cloud's largest extent. builder keeps its memory
// from frame to frame.
struct DisplayLevel {
  PointCloud points;
  float cell = 0;
  int quant_bits = 0;
};
DisplayLevel display_level(const PointCloud& placed, const DisplayAware& aware, LodBuilder& builder);
// The same, its points the builder's own (valid until its next build): nothing copied.
struct DisplayLevelView {
  const PointCloud* points = nullptr;
  float cell = 0;
  int quant_bits = 0;
};
DisplayLevelView display_level_view(const PointCloud& placed, const DisplayAware& aware, LodBuilder& builder);

// Where served messages go (a publisher, or a recording); the error stops serving.
using MessageSink = std::function<Status(std::span<const char> message)>;
using ServeCallback = std::function<void(const ServeProgress&)>;

// Serves until options.frames are sent or *stop becomes true. An error when a frame cannot
// be made or encoded, or the socket fails.
Status serve(FramePlacer& frames, Publisher& publisher, const ServeOptions& options, const ServeCallback& progress,
             const std::atomic<bool>& stop);
Status serve(FramePlacer& frames, const MessageSink& sink, const ServeOptions& options, const ServeCallback& progress,
             const std::atomic<bool>& stop);

// Frames encoded for the stream beforehand, served as they are (--pre-encoded): a recording's
// .pxf files (versions 2 and 3: each frame's chunk messages, every one checked as a panel
// checks it, its CRC included, and the frame's chunks against each other) or .drc files
// (version 1: each a point cloud carrying what encode_frame writes, POSITION float x 3, COLOR
// uint8 x 3, the radius, checked from its Draco header alone, io/draco.h inspect_draco). Checked when read
// for a frame; no point is ever decoded here.
class EncodedFrames {
 public:
  // input: a .pxf or .drc file (sent again and again), a directory of them or a glob
  // (looping, in name order), all of one kind. An error when there is none, or one is
  // neither, or the kinds mix.
  static StatusOr<EncodedFrames> open(const std::string& input);
  std::size_t size() const { return files_.size(); }
  const std::string& file(std::size_t f) const { return files_[f % files_.size()]; }
  bool chunked() const { return chunked_; }  // .pxf: version 2 or 3 (as recorded)
  // Frame f (the file f mod size()) as frame `sequence`, sent now: its messages (one for
  // version 1, a chunk's each for versions 2 and 3) and points; an error names the file that
  // cannot be read or is not a stream frame.
  struct Message {
    std::vector<std::vector<char>> messages;
    std::size_t points = 0;
    std::size_t payload_bytes = 0;
  };
  StatusOr<Message> message(std::size_t f, std::uint64_t sequence) const;

 private:
  std::vector<std::string> files_;
  bool chunked_ = false;
};
Status serve(const EncodedFrames& frames, const MessageSink& sink, const ServeOptions& options, const ServeCallback& progress,
             const std::atomic<bool>& stop);

// A recording (--record DIR): each frame written to DIR, numbered from 0 in the order sent:
// a chunked frame's chunk messages, once every one of them has come, to frame_NNNNNN.pxf; a
// version 1 message's payload to frame_NNNNNN.drc. The files go to a directory beside DIR,
// renamed to DIR by finish(), so that DIR holds a whole recording or none: DIR must not exist
// or be empty. A frame whose chunks do not come whole and in one run (another frame's
// between them, one twice, the last frame cut short at finish()) is an error, as are
// versions mixed. Destroyed without finish(), what was written is removed.
class Recording {
 public:
  static StatusOr<std::unique_ptr<Recording>> start(const std::string& dir);
  ~Recording();
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;
  Status write(std::span<const char> message);
  Status finish();
  std::size_t frames() const { return frames_; }

 private:
  Recording(std::string dir, std::string work) : dir_(std::move(dir)), work_(std::move(work)) {}
  std::string dir_, work_;
  std::size_t frames_ = 0;
  bool finished_ = false;
  int version_ = 0;                // of the messages so far (0: none yet)
  std::vector<char> frame_;        // the chunked frame in progress: its chunk messages
  std::vector<bool> chunk_seen_;   // its chunks come so far (empty: no frame in progress)
  std::uint64_t frame_sequence_ = 0;
  std::size_t chunks_seen_ = 0;
};

}  // namespace px
