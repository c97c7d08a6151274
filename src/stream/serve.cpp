#include "stream/serve.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <system_error>
#include <thread>

#include "io/cloud_io.h"
#include "io/draco.h"
#include "io/file_io.h"
#include "lod/lod_view.h"

namespace px {
namespace {

using Clock = std::chrono::steady_clock;

// Frame f of a stream paced to options.fps: send(f, p) makes and sends it and fills p's
// frame fields; progress then gets p. Frame f is due at start + f periods; one that is late
// goes at once (no catching up).
Status paced(const ServeOptions& options, const ServeCallback& progress, const std::atomic<bool>& stop,
             const std::function<Status(std::size_t f, ServeProgress& p)>& send) {
  const auto start = Clock::now();
  const auto period = options.fps > 0 ? std::chrono::duration<double>(1.0 / options.fps) : std::chrono::duration<double>(0);
  ServeProgress p;
  for (std::size_t f = 0; (options.frames == 0 || f < options.frames) && !stop.load(); ++f) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(period * double(f)));
    PX_RETURN_IF_ERROR(send(f, p));
    p.sent = f + 1;
    p.seconds = ms_since(start) / 1000.0;
    if (progress) progress(p);
  }
  return ok_status();
}

}  // namespace

std::size_t auto_chunk_points(const Display& d) { return d.tile.alone() ? FrameEncoding{}.chunk_points : kWallChunkPoints; }

DisplayLevelView display_level_view(const PointCloud& placed, const DisplayAware& aware, LodBuilder& builder) {
  DisplayLevelView out;
  const Bounds placed_bounds = bounds_in_parallel(placed);  // once, for the cell and the builder's grid
  out.cell = finest_useful_cell(double(placed_bounds.max[2]), aware.display, aware.tolerance_px);
  LodBuildOptions o;
  o.bounds = &placed_bounds;
  o.method = LodMethod::Sort;  // the per-frame builder, as the renderer picks it for a stream
  o.finest_cell = out.cell;
  o.keep_input = false;        // only the voxel levels: the finest is what the display shows,
  o.finest_only = true;        // and the only one built
  const Lod& lod = builder.build(placed, o);
  out.points = &lod.levels.front().points;
  // Draco's step is the largest extent / (2^bits - 1): a step of cell_fraction cells.
  const std::array<float, 3> e = bounds(*out.points).extent();
  const double range = std::max({double(e[0]), double(e[1]), double(e[2])});
  const double steps = range / (double(lod.levels.front().cell) * aware.cell_fraction);
  out.quant_bits = std::clamp(int(std::ceil(std::log2(steps + 1.0))), 1, 30);
  return out;
}

DisplayLevel display_level(const PointCloud& placed, const DisplayAware& aware, LodBuilder& builder) {
  const DisplayLevelView v = display_level_view(placed, aware, builder);
  return DisplayLevel{*v.points, v.cell, v.quant_bits};
}

Status serve(FramePlacer& frames, Publisher& publisher, const ServeOptions& options, const ServeCallback& progress,
             const std::atomic<bool>& stop) {
  return serve(frames, [&](std::span<const char> m) { return publisher.send(m); }, options, progress, stop);
}

namespace {

// A frame made by the first stage of serve's pipeline for its second to encode: the frame
// as sent (split into chunks; version 1: whole), its own copy, so that the next frame is
// made while this one encodes, and its figures. A display-aware level sent in chunks is
// left in the slot's own builder instead, for the second stage to split: the level of
// detail is the first stage's largest cost (docs/streaming.md), the split is its copy.
struct MadeFrame {
  Status status = ok_status();  // the frame could not be made: serving stops with this
  FrameChunks chunks;           // versions 3 (chunk_points > 0)
  PointCloud whole;             // version 1
  LodBuilder builder;           // the display-aware level's, this slot's (its memory kept from frame to frame)
  const PointCloud* level = nullptr;  // that level's points, in builder, not yet split (or none)
  std::size_t points = 0, points_sent = 0;
  int quant_bits = 0;
  double make_ms = 0, reduce_ms = 0, split_ms = 0;
};

// The two stages' hand-over: frame f is made into slot f mod 2 once the frame before it there
// is encoded, and encoded once it is made. So one frame waits at most (a queue of one) while
// one encodes, and the slots' memory is kept from frame to frame. Every wait gives up within
// kPoll to look at `stop`.
class Pipeline {
 public:
  static constexpr auto kPoll = std::chrono::milliseconds(100);
  // The slot for frame f, free; nullptr once stopped.
  MadeFrame* to_make(std::size_t f) { return wait(f, false); }
  // The slot of frame f, made; nullptr once stopped.
  MadeFrame* to_encode(std::size_t f) { return wait(f, true); }
  void made(std::size_t f) { set(f, true); }
  void encoded(std::size_t f) { set(f, false); }
  void stop() {
    std::lock_guard lock(mutex_);
    stopped_ = true;
    changed_.notify_all();
  }

 private:
  MadeFrame* wait(std::size_t f, bool made) {
    std::unique_lock lock(mutex_);
    while (!stopped_ && made_[f % 2] != made) changed_.wait_for(lock, kPoll);
    return stopped_ ? nullptr : &slots_[f % 2];
  }
  void set(std::size_t f, bool made) {
    std::lock_guard lock(mutex_);
    made_[f % 2] = made;
    changed_.notify_all();
  }
  std::mutex mutex_;
  std::condition_variable changed_;
  std::array<MadeFrame, 2> slots_;
  std::array<bool, 2> made_{false, false};
  bool stopped_ = false;
};

// The first stage: frame f made (placed), reduced to the display's level, split (a
// display-aware level in chunks: left in the slot's builder for the second stage).
void make_frame(FramePlacer& frames, std::size_t f, const ServeOptions& options, MadeFrame& out) {
  auto t = Clock::now();
  StatusOr<PlacedFrame*> placed = frames.frame(f);
  if (!placed.ok()) {
    out.status = placed.status();
    return;
  }
  out.status = ok_status();
  out.make_ms = ms_since(t);
  const PointCloud* cloud = placed.value()->cloud;
  out.points = cloud->size();
  out.quant_bits = options.encoding.quant_bits;
  out.reduce_ms = out.split_ms = 0;
  out.level = nullptr;
  if (options.display_aware) {
    t = Clock::now();
    const DisplayLevelView level = display_level_view(*cloud, *options.display_aware, out.builder);
    out.reduce_ms = ms_since(t);
    cloud = level.points;  // the slot's builder's, until its next frame in this slot
    out.quant_bits = level.quant_bits;
  }
  out.points_sent = cloud->size();
  if (options.display_aware && options.encoding.chunk_points > 0) {
    out.level = cloud;  // split by the second stage
    return;
  }
  t = Clock::now();
  if (options.encoding.chunk_points == 0) out.whole = *cloud;  // version 1 (assigned: the slot's memory kept)
  else split_frame(*cloud, options.encoding.chunk_points, out.chunks);
  out.split_ms = ms_since(t);
}

}  // namespace

// Two stages on two threads: this one encodes and sends frame f (each chunk as soon as it is
// encoded) while a second makes frame f + 1 (the source, the level of detail, the split; a
// display-aware level in chunks is split here, before its encode).
Status serve(FramePlacer& frames, const MessageSink& sink, const ServeOptions& options, const ServeCallback& progress,
             const std::atomic<bool>& stop) {
  Pipeline pipeline;
  std::thread maker([&] {
    for (std::size_t f = 0; options.frames == 0 || f < options.frames; ++f) {
      MadeFrame* slot = pipeline.to_make(f);
      if (!slot) return;
      make_frame(frames, f, options, *slot);
      pipeline.made(f);
      if (!slot->status.ok()) return;
    }
  });
  const Status served = paced(options, progress, stop, [&](std::size_t f, ServeProgress& p) -> Status {
    MadeFrame* made = pipeline.to_encode(f);
    PX_ASSERT(made);  // only this thread stops the pipeline
    PX_RETURN_IF_ERROR(made->status);
    FrameEncoding e = options.encoding;
    e.quant_bits = made->quant_bits;
    const bool v1 = e.chunk_points == 0;
    p.message_bytes = p.payload_bytes = p.chunks = 0;
    // (one pointer captured: a std::function holds it without allocating)
    struct Sending {
      const MessageSink& sink;
      ServeProgress& p;
      std::size_t header_bytes;
    } sending{sink, p, v1 ? kFrameHeaderBytes : kChunkHeaderBytes};
    const auto send = [s = &sending](std::span<const char> m) -> Status {
      PX_RETURN_IF_ERROR(s->sink(m));
      s->p.message_bytes += m.size();
      s->p.payload_bytes += m.size() - s->header_bytes;
      ++s->p.chunks;
      return ok_status();
    };
    if (made->level) {  // a display-aware level, in its slot's builder until this frame is encoded
      const auto ts = Clock::now();
      split_frame(*made->level, e.chunk_points, made->chunks);
      made->split_ms = ms_since(ts);
    }
    const auto t = Clock::now();
    if (v1) {  // version 1: one Draco message
      PX_ASSIGN_OR_RETURN(const std::vector<char> message, encode_frame(made->whole, f, e));
      p.encode_ms = ms_since(t);
      PX_RETURN_IF_ERROR(send(message));
    } else {
      PX_RETURN_IF_ERROR(encode_chunks(made->chunks, f, e, send));  // each chunk sent as it is encoded
      p.encode_ms = ms_since(t);
    }
    p.make_ms = made->make_ms;
    p.reduce_ms = made->reduce_ms;
    p.split_ms = made->split_ms;
    p.points = made->points;
    p.points_sent = made->points_sent;
    p.quant_bits = e.quant_bits;
    pipeline.encoded(f);
    return ok_status();
  });
  pipeline.stop();
  maker.join();
  return served;
}

namespace {

bool has_extension(const std::string& file, const char* ext) {
  std::string e = std::filesystem::path(file).extension().string();
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e == ext;
}

// A .pxf file's messages: each the length its header says (header_bytes + payload_bytes),
// checked as a panel checks it; then the frame's chunks against each other (the same
// sequence, chunk count and frame points, every index once, points adding up).
StatusOr<std::vector<FrameView>> split_recorded_frame(std::span<const char> bytes, const std::string& name) {
  std::vector<FrameView> chunks;
  std::size_t at = 0;
  const auto bad = [&](const std::string& why) {
    return Status::error(name + ": byte " + std::to_string(at) + ": " + why + " (a recording's .pxf frames are the stream's chunk messages)");
  };
  while (at < bytes.size()) {
    if (bytes.size() - at < kChunkHeaderBytesV2) return bad("a chunk header cut short");
    const std::size_t length = std::size_t(get_le(bytes.data() + at + 6, 2)) + std::size_t(get_le(bytes.data() + at + 28, 4));
    if (length > bytes.size() - at) return bad("a chunk of " + std::to_string(length) + " bytes cut short");
    StatusOr<FrameView> v = parse_frame_message(bytes.subspan(at, length), length);
    if (!v.ok()) return bad(v.status().message());
    const std::uint16_t version = v.value().header.version;
    if (version != kChunkVersion && version != kChunkVersion2) return bad("a version " + std::to_string(version) + " message");
    if (!chunks.empty()) {
      const FrameHeader &a = chunks.front().header, &b = v.value().header;
      if (b.version != a.version || b.sequence != a.sequence || b.chunk_count != a.chunk_count || b.frame_points != a.frame_points)
        return bad("a chunk of another frame");
    }
    chunks.push_back(v.value());
    at += length;
  }
  if (chunks.empty()) return bad("no chunk");
  const FrameHeader& h = chunks.front().header;
  std::vector<bool> seen(h.chunk_count, false);
  std::uint64_t points = 0;
  for (const FrameView& c : chunks) {
    if (seen[c.header.chunk_index]) return Status::error(name + ": chunk " + std::to_string(c.header.chunk_index) + " twice");
    seen[c.header.chunk_index] = true;
    points += c.header.point_count;
  }
  if (chunks.size() != h.chunk_count)
    return Status::error(name + ": " + std::to_string(chunks.size()) + " of the frame's " + std::to_string(h.chunk_count) + " chunks");
  if (points != h.frame_points)
    return Status::error(name + ": the chunks hold " + std::to_string(points) + " points; the frame says " + std::to_string(h.frame_points));
  return chunks;
}

}  // namespace

StatusOr<EncodedFrames> EncodedFrames::open(const std::string& input) {
  std::vector<std::string> files;
  std::error_code ec;
  if (std::filesystem::is_directory(input, ec)) {  // a recording: its .pxf or .drc files (another cloud file is refused below)
    for (const auto& e : std::filesystem::directory_iterator(input, ec))
      if (e.is_regular_file() && (has_extension(e.path().string(), ".pxf") || format_from_extension(e.path().string())))
        files.push_back(e.path().string());
    if (ec) return Status::error(input + ": cannot list the directory: " + ec.message());
    if (files.empty()) return Status::error(input + ": the directory holds no recorded frames (.pxf or .drc files)");
    std::sort(files.begin(), files.end());
  } else {
    PX_ASSIGN_OR_RETURN(FrameFiles f, frame_files(input));
    files = std::move(f.files);
  }
  EncodedFrames e;
  e.chunked_ = has_extension(files.front(), ".pxf");
  for (const std::string& file : files) {
    const bool pxf = has_extension(file, ".pxf");
    if (!pxf && format_from_extension(file) != CloudFormat::Draco)
      return Status::error(file + ": not a .pxf or .drc file (pre-encoded frames are sent as they are: a recording's frames)");
    if (pxf != e.chunked_)
      return Status::error(file + ": a " + (pxf ? ".pxf" : ".drc") + " frame among " + (e.chunked_ ? ".pxf" : ".drc") +
                           " ones: a recording's frames are all of one version");
  }
  e.files_ = std::move(files);
  return e;
}

StatusOr<EncodedFrames::Message> EncodedFrames::message(std::size_t f, std::uint64_t sequence) const {
  const std::string& name = file(f);
  PX_ASSIGN_OR_RETURN(const std::vector<char> payload, read_file(name));
  if (chunked_) {  // versions 2 and 3: every chunk under a fresh sequence, send time and CRC, in its version
    PX_ASSIGN_OR_RETURN(const std::vector<FrameView> chunks, split_recorded_frame(payload, name));
    Message m;
    const std::int64_t now = now_us();
    for (const FrameView& c : chunks) {
      FrameHeader h = c.header;
      h.sequence = sequence;
      h.send_time_us = now;
      m.messages.push_back(make_chunk_message(h, c.payload));
      m.payload_bytes += c.payload.size();
    }
    m.points = chunks.front().header.frame_points;
    return m;
  }
  PX_ASSIGN_OR_RETURN(const DracoLayout l, inspect_draco(payload, name));
  const auto not_frame = [&](const std::string& why) {
    return Status::error(name + ": not a stream frame (" + why + "; a recording's frames are the stream's Draco payloads)");
  };
  if (l.mesh) return not_frame("a Draco mesh, not a point cloud");
  if (!l.position || !l.color || !l.radius)
    return not_frame(std::string("no ") + (!l.position ? "float POSITION" : !l.color ? "uint8 RGB COLOR" : "radius") +
                     " attribute");
  if (l.points == 0 || l.points > kMaxFramePoints)
    return not_frame(std::to_string(l.points) + " points; a frame holds 1 to " + std::to_string(kMaxFramePoints));
  if (payload.size() > 0xffffffffu) return not_frame("over 4 GiB");
  FrameHeader h;
  h.sequence = sequence;
  h.send_time_us = now_us();
  h.point_count = std::uint32_t(l.points);
  Message m;
  m.messages.push_back(make_frame_message(h, payload));
  m.points = l.points;
  m.payload_bytes = payload.size();
  return m;
}

Status serve(const EncodedFrames& frames, const MessageSink& sink, const ServeOptions& options, const ServeCallback& progress,
             const std::atomic<bool>& stop) {
  return paced(options, progress, stop, [&](std::size_t f, ServeProgress& p) -> Status {
    const auto t = Clock::now();
    PX_ASSIGN_OR_RETURN(const EncodedFrames::Message m, frames.message(f, f));
    p.make_ms = ms_since(t);  // read, checked and framed: nothing encoded
    p.reduce_ms = p.split_ms = p.encode_ms = 0;
    p.message_bytes = 0;
    for (const std::vector<char>& message : m.messages) {
      PX_RETURN_IF_ERROR(sink(message));
      p.message_bytes += message.size();
    }
    p.points = p.points_sent = m.points;
    p.payload_bytes = m.payload_bytes;
    p.chunks = m.messages.size();
    p.quant_bits = 0;  // as recorded
    return ok_status();
  });
}

StatusOr<std::unique_ptr<Recording>> Recording::start(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !(fs::is_directory(dir, ec) && fs::is_empty(dir, ec)))
    return Status::error(dir + ": exists and is not an empty directory (a recording goes to a new one)");
  const fs::path target = fs::path(dir).lexically_normal();
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) return Status::error(dir + ": cannot create " + parent.string() + ": " + ec.message());
  const fs::path work = parent / ("." + target.filename().string() + ".recording-" + std::to_string(::getpid()));
  fs::remove_all(work, ec);
  if (!fs::create_directory(work, ec) || ec)
    return Status::error(dir + ": cannot create " + work.string() + ": " + ec.message());
  return std::unique_ptr<Recording>(new Recording(dir, work.string()));
}

Recording::~Recording() {
  if (finished_) return;
  std::error_code ec;
  std::filesystem::remove_all(work_, ec);  // a recording that did not finish leaves nothing
}

Status Recording::write(std::span<const char> message) {
  PX_ASSIGN_OR_RETURN(const FrameView v, parse_frame_message(message, message.size()));
  const FrameHeader& h = v.header;
  if (version_ != 0 && h.version != version_)
    return Status::error("a version " + std::to_string(h.version) + " message after version " + std::to_string(version_) +
                         " ones: a recording's frames are all of one version");
  version_ = h.version;
  char name[32];
  if (h.version == kFrameVersion) {
    std::snprintf(name, sizeof name, "frame_%06zu.drc", frames_);
    const std::span<const char> payload = v.payload;
    PX_RETURN_IF_ERROR(write_file_atomic((std::filesystem::path(work_) / name).string(), [&](std::FILE* f) -> Status {
      std::fwrite(payload.data(), 1, payload.size(), f);  // write_file_atomic checks the stream
      return ok_status();
    }));
    ++frames_;
    return ok_status();
  }
  // Versions 2 and 3: the frame's chunks gathered, written once the last has come.
  if (chunk_seen_.empty()) {
    chunk_seen_.assign(h.chunk_count, false);
    frame_sequence_ = h.sequence;
    chunks_seen_ = 0;
    frame_.clear();
  } else if (h.sequence != frame_sequence_ || h.chunk_count != chunk_seen_.size()) {
    return Status::error("frame " + std::to_string(h.sequence) + "'s chunk " + std::to_string(h.chunk_index) + " before frame " +
                         std::to_string(frame_sequence_) + " was whole (" + std::to_string(chunks_seen_) + " of its " +
                         std::to_string(chunk_seen_.size()) + " chunks)");
  }
  if (chunk_seen_[h.chunk_index])
    return Status::error("frame " + std::to_string(h.sequence) + "'s chunk " + std::to_string(h.chunk_index) + " twice");
  chunk_seen_[h.chunk_index] = true;
  ++chunks_seen_;
  frame_.insert(frame_.end(), message.begin(), message.end());
  if (chunks_seen_ < chunk_seen_.size()) return ok_status();
  std::snprintf(name, sizeof name, "frame_%06zu.pxf", frames_);
  PX_RETURN_IF_ERROR(write_file_atomic((std::filesystem::path(work_) / name).string(), [&](std::FILE* f) -> Status {
    std::fwrite(frame_.data(), 1, frame_.size(), f);
    return ok_status();
  }));
  chunk_seen_.clear();
  ++frames_;
  return ok_status();
}

Status Recording::finish() {
  namespace fs = std::filesystem;
  if (!chunk_seen_.empty())
    return Status::error("the last frame (" + std::to_string(frame_sequence_) + ") came with " + std::to_string(chunks_seen_) +
                         " of its " + std::to_string(chunk_seen_.size()) + " chunks: nothing recorded");
  std::error_code ec;
  if (fs::exists(dir_, ec)) fs::remove(dir_, ec);  // empty, as start() checked
  fs::rename(work_, dir_, ec);
  if (ec) return Status::error(dir_ + ": cannot rename " + work_ + " to it: " + ec.message());
  finished_ = true;
  return ok_status();
}

}  // namespace px
