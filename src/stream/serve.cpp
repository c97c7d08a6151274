#include "stream/serve.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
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

DisplayLevel display_level(const PointCloud& placed, const DisplayAware& aware, LodBuilder& builder) {
  DisplayLevel out;
  out.cell = finest_useful_cell(placed, aware.display, aware.tolerance_px);
  LodBuildOptions o;
  o.method = LodMethod::Sort;  // the per-frame builder, as the renderer picks it for a stream
  o.finest_cell = out.cell;
  o.keep_input = false;        // only the voxel levels: the finest is what the display shows
  const Lod& lod = builder.build(placed, o);
  out.points = lod.levels.front().points;
  // Draco's step is the largest extent / (2^bits - 1): a step of cell_fraction cells.
  const std::array<float, 3> e = bounds(out.points).extent();
  const double range = std::max({double(e[0]), double(e[1]), double(e[2])});
  const double steps = range / (double(lod.levels.front().cell) * aware.cell_fraction);
  out.quant_bits = std::clamp(int(std::ceil(std::log2(steps + 1.0))), 1, 30);
  return out;
}

Status serve(FramePlacer& frames, Publisher& publisher, const ServeOptions& options, const ServeCallback& progress,
             const std::atomic<bool>& stop) {
  return serve(frames, [&](std::span<const char> m) { return publisher.send(m); }, options, progress, stop);
}

Status serve(FramePlacer& frames, const MessageSink& sink, const ServeOptions& options, const ServeCallback& progress,
             const std::atomic<bool>& stop) {
  LodBuilder builder;
  return paced(options, progress, stop, [&](std::size_t f, ServeProgress& p) -> Status {
    auto t = Clock::now();
    PX_ASSIGN_OR_RETURN(PlacedFrame* frame, frames.frame(f));
    p.make_ms = ms_since(t);
    const PointCloud* cloud = frame->cloud;
    FrameEncoding e = options.encoding;
    DisplayLevel level;
    p.reduce_ms = 0;
    if (options.display_aware) {
      t = Clock::now();
      level = display_level(*cloud, *options.display_aware, builder);
      p.reduce_ms = ms_since(t);
      cloud = &level.points;
      e.quant_bits = level.quant_bits;
    }
    FrameMessages messages;
    p.split_ms = 0;
    if (e.chunk_points == 0) {  // version 1: one Draco message
      t = Clock::now();
      PX_ASSIGN_OR_RETURN(std::vector<char> message, encode_frame(*cloud, f, e));
      p.encode_ms = ms_since(t);
      messages.push_back(std::move(message));
    } else {
      t = Clock::now();
      const FrameChunks chunks = split_frame(*cloud, e.chunk_points);
      p.split_ms = ms_since(t);
      t = Clock::now();
      PX_ASSIGN_OR_RETURN(messages, encode_chunks(chunks, f, e));
      p.encode_ms = ms_since(t);
    }
    p.message_bytes = p.payload_bytes = 0;
    for (const std::vector<char>& m : messages) {
      PX_RETURN_IF_ERROR(sink(m));
      p.message_bytes += m.size();
      p.payload_bytes += m.size() - (e.chunk_points == 0 ? kFrameHeaderBytes : kChunkHeaderBytes);
    }
    p.chunks = messages.size();
    p.points = frame->cloud->size();
    p.points_sent = cloud->size();
    p.quant_bits = e.quant_bits;
    return ok_status();
  });
}

StatusOr<EncodedFrames> EncodedFrames::open(const std::string& input) {
  PX_ASSIGN_OR_RETURN(FrameFiles f, frame_files(input));
  for (const std::string& file : f.files) {
    if (format_from_extension(file) != CloudFormat::Draco)
      return Status::error(file + ": not a .drc file (pre-encoded frames are sent as they are: Draco payloads)");
  }
  EncodedFrames e;
  e.files_ = std::move(f.files);
  return e;
}

StatusOr<EncodedFrames::Message> EncodedFrames::message(std::size_t f, std::uint64_t sequence) const {
  const std::string& name = file(f);
  PX_ASSIGN_OR_RETURN(const std::vector<char> payload, read_file(name));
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
  return Message{make_frame_message(h, payload), l.points};
}

Status serve(const EncodedFrames& frames, const MessageSink& sink, const ServeOptions& options, const ServeCallback& progress,
             const std::atomic<bool>& stop) {
  return paced(options, progress, stop, [&](std::size_t f, ServeProgress& p) -> Status {
    const auto t = Clock::now();
    PX_ASSIGN_OR_RETURN(const EncodedFrames::Message m, frames.message(f, f));
    p.make_ms = ms_since(t);  // read, checked and framed: nothing encoded
    p.reduce_ms = p.split_ms = p.encode_ms = 0;
    PX_RETURN_IF_ERROR(sink(m.bytes));
    p.points = p.points_sent = m.points;
    p.message_bytes = m.bytes.size();
    p.payload_bytes = m.bytes.size() - kFrameHeaderBytes;
    p.chunks = 1;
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
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06zu.drc", frames_);
  PX_ASSIGN_OR_RETURN(const FrameView v, parse_frame_message(message, message.size()));
  if (v.header.version != kFrameVersion)
    return Status::error("a recording holds version 1 frames (one Draco file each), not chunks: --chunk-points 0");
  const std::span<const char> payload = v.payload;
  PX_RETURN_IF_ERROR(write_file_atomic((std::filesystem::path(work_) / name).string(), [&](std::FILE* f) -> Status {
    std::fwrite(payload.data(), 1, payload.size(), f);  // write_file_atomic checks the stream
    return ok_status();
  }));
  ++frames_;
  return ok_status();
}

Status Recording::finish() {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir_, ec)) fs::remove(dir_, ec);  // empty, as start() checked
  fs::rename(work_, dir_, ec);
  if (ec) return Status::error(dir_ + ": cannot rename " + work_ + " to it: " + ec.message());
  finished_ = true;
  return ok_status();
}

}  // namespace px
