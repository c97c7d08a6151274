#include "source/copc_loader.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <unordered_set>

namespace px {
namespace {

template <typename T>
void append(std::vector<T>& to, const std::vector<T>& from, std::size_t begin, std::size_t end) {
  if (!from.empty()) to.insert(to.end(), from.begin() + std::ptrdiff_t(begin), from.begin() + std::ptrdiff_t(end));
}

// Appends points [begin, end) of `from` to `to`, in every column `from` has (to's are its).
void append_points(PointCloud& to, const PointCloud& from, std::size_t begin, std::size_t end) {
  append(to.x, from.x, begin, end), append(to.y, from.y, begin, end), append(to.z, from.z, begin, end);
  append(to.color, from.color, begin, end), append(to.radius, from.radius, begin, end);
  append(to.intensity, from.intensity, begin, end), append(to.classification, from.classification, begin, end);
  append(to.class_flags, from.class_flags, begin, end), append(to.return_number, from.return_number, begin, end);
  append(to.return_count, from.return_count, begin, end), append(to.scan_angle, from.scan_angle, begin, end);
  append(to.gps_time, from.gps_time, begin, end), append(to.color16, from.color16, begin, end);
  append(to.nir, from.nir, begin, end);
}

// A cloud's description without its points.
PointCloud empty_like(const PointCloud& c) {
  PointCloud out;
  out.origin = c.origin;
  out.quantization = c.quantization;
  out.has_file_color = c.has_file_color;
  out.categorical_color = c.categorical_color;
  out.up = c.up;
  return out;
}

// The colour of a set of nodes as one read of them all makes it (io/las.cpp finish_color):
// 16-bit, unless no value of the set exceeds 255 (a file written 8-bit).
void finish_set_color(PointCloud& c) {
  if (c.color16.empty()) return;
  std::uint32_t seen = 0;
  for (const Rgb16& v : c.color16) seen |= std::uint32_t(v.r | v.g | v.b);
  const int shift = seen > 255 ? 8 : 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Rgb16 v = c.color16[i];
    c.color[i] = pack_rgba(std::uint8_t(v.r >> shift), std::uint8_t(v.g >> shift), std::uint8_t(v.b >> shift));
  }
}

}  // namespace

std::size_t cloud_bytes(const PointCloud& c) {
  return (c.x.size() + c.y.size() + c.z.size() + c.radius.size() + c.intensity.size() + c.scan_angle.size()) * sizeof(float) +
         c.color.size() * sizeof(Rgba8) + c.classification.size() + c.class_flags.size() + c.return_number.size() +
         c.return_count.size() + c.gps_time.size() * sizeof(double) + c.color16.size() * sizeof(Rgb16) +
         c.nir.size() * sizeof(std::uint16_t);
}

std::size_t CopcLoader::KeyHash::operator()(const CopcKey& k) const {
  const std::uint64_t h = (std::uint64_t(std::uint32_t(k.x)) * 0x9E3779B97F4A7C15ull) ^
                          (std::uint64_t(std::uint32_t(k.y)) * 0xC2B2AE3D27D4EB4Full) ^
                          (std::uint64_t(std::uint32_t(k.z)) * 0x165667B19E3779F9ull) ^ std::uint64_t(k.level);
  return std::size_t(h ^ (h >> 29));
}

StatusOr<std::unique_ptr<CopcLoader>> CopcLoader::open(const std::string& path, const Display& d,
                                                       const CopcLoaderOptions& options) {
  std::unique_ptr<CopcLoader> l(new CopcLoader(d, options));
  l->path_ = path;
  std::span<const char> bytes;
  CopcFetch fetch;
  if (is_http_url(path)) {
    PX_ASSIGN_OR_RETURN(l->remote_, HttpFile::open(path));
    if (!is_copc(l->remote_->bytes())) return std::unique_ptr<CopcLoader>();  // (the first request holds the info VLR's place)
    bytes = l->remote_->bytes();
    fetch = [remote = l->remote_.get()](std::span<const ByteRange> ranges) { return remote->fetch(ranges); };
  } else {
    PX_ASSIGN_OR_RETURN(MappedFile file, MappedFile::open(path));
    if (!is_copc(file.bytes())) return std::unique_ptr<CopcLoader>();
    l->local_.emplace(std::move(file));
    bytes = l->local_->bytes();
  }
  PX_ASSIGN_OR_RETURN(CopcReader reader, CopcReader::open(bytes, path, std::move(fetch)));
  l->reader_.emplace(std::move(reader));
  const LasHeaderInfo& h = l->reader_->header();
  l->bounds_ = turned_bounds(h.min, h.max, options.up);
  l->placement_ = compute_placement(l->bounds_.first, l->bounds_.second, d, options.fit);
  l->tolerance_px_ = options.tolerance_px;
  PX_RETURN_IF_ERROR(l->load(PointPose{}, options.tolerance_px));
  l->thread_ = std::thread([p = l.get()] { p->run(); });
  return l;
}

CopcLoader::~CopcLoader() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void CopcLoader::request(const PointPose& pose) {
  {
    std::lock_guard lock(mutex_);
    pending_ = last_pose_ = pose;
  }
  wake_.notify_all();
}

void CopcLoader::set_tolerance(double tolerance_px) {
  {
    std::lock_guard lock(mutex_);
    if (tolerance_px == tolerance_px_) return;
    tolerance_px_ = tolerance_px;
    pending_ = last_pose_;
  }
  wake_.notify_all();
}

double CopcLoader::tolerance_px() const {
  std::lock_guard lock(mutex_);
  return tolerance_px_;
}

std::shared_ptr<const CopcSet> CopcLoader::newest() const {
  std::lock_guard lock(mutex_);
  return newest_;
}

Status CopcLoader::take_error() {
  std::lock_guard lock(mutex_);
  return std::exchange(error_, ok_status());
}

bool CopcLoader::idle() const {
  std::lock_guard lock(mutex_);
  return !busy_ && !pending_;
}

bool CopcLoader::wait_idle(double timeout_s) const {
  std::unique_lock lock(mutex_);
  return done_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return !busy_ && !pending_; });
}

void CopcLoader::set_finish(std::function<void(CopcSet&)> finish) {
  std::lock_guard lock(mutex_);
  finish_ = std::move(finish);
}

Status CopcLoader::intact() const { return local_ ? local_->intact() : ok_status(); }

void CopcLoader::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || pending_.has_value(); });
    if (stop_) return;
    const PointPose pose = *pending_;
    const double tolerance_px = tolerance_px_;
    pending_.reset();
    busy_ = true;
    lock.unlock();
    const Status loaded = load(pose, tolerance_px);
    lock.lock();
    busy_ = false;
    if (!loaded.ok()) error_ = loaded;
    done_.notify_all();
  }
}

Status CopcLoader::load(const PointPose& pose, double tolerance_px) {
  const auto t0 = std::chrono::steady_clock::now();
  CopcReader& r = *reader_;
  StatusOr<std::vector<CopcShownNode>> walked = select_copc_shown(r, display_, placement_, options_.up, tolerance_px, pose);
  // A local file cut or changed under the walk or the decoding (pages and nodes past a cut
  // read as zeros) is that error, checked once the bytes are read: before anything read is used.
  if (!walked.ok()) PX_RETURN_IF_ERROR(intact());
  PX_RETURN_IF_ERROR(walked.status());
  const std::vector<CopcShownNode> wanted = std::move(walked).value();
  std::size_t decoded = 0;
  if (bytes_per_point_ == 0) {
    // The first load: the first node of the walk (the root) alone, for the cloud's origin (its
    // first point, as one read of the walk's nodes has it) and what a point costs decoded.
    if (wanted.empty()) return Status::error(path_ + ": the COPC hierarchy lists no node with points at its root");
    const CopcNode& first = wanted.front().node;
    StatusOr<PointCloud> read = r.read(std::span<const CopcNode>(&first, 1));
    PX_RETURN_IF_ERROR(intact());
    PX_ASSIGN_OR_RETURN(PointCloud root, std::move(read));
    bytes_per_point_ = double(cloud_bytes(root)) / double(std::max<std::size_t>(root.size(), 1));
    if (double(first.points) * bytes_per_point_ > double(options_.budget_bytes)) {
      char mib[96];
      std::snprintf(mib, sizeof mib, "%.2f MiB holds not even the root node's %u points (%.2f MiB decoded)",
                    double(options_.budget_bytes) / 1048576.0, first.points, double(first.points) * bytes_per_point_ / 1048576.0);
      return Status::error(path_ + ": a COPC budget of " + mib);
    }
    origin_ = root.origin;
    held_[first.key] = std::make_shared<const PointCloud>(std::move(root));
    ++decoded;
  }
  const std::uint64_t max_points = std::uint64_t(double(options_.budget_bytes) / bytes_per_point_);
  const std::vector<CopcShownNode> kept = within_points(wanted, max_points);
  std::unordered_set<CopcKey, KeyHash> keep;
  for (const CopcShownNode& n : kept) keep.insert(n.node.key);
  // What is no longer chosen goes before anything new is decoded: the held never exceed the budget.
  for (auto it = held_.begin(); it != held_.end();) it = keep.count(it->first) ? std::next(it) : held_.erase(it);
  std::vector<CopcNode> fresh;
  for (const CopcShownNode& n : kept)
    if (!held_.count(n.node.key)) fresh.push_back(n.node);
  if (fresh.empty()) PX_RETURN_IF_ERROR(intact());  // (the walk's pages)
  if (!fresh.empty()) {                             // in parallel (one read: decode_laz_chunks), in the first set's origin
    StatusOr<PointCloud> read = r.read(fresh, &origin_);
    PX_RETURN_IF_ERROR(intact());  // (nothing held yet of what was read)
    PX_ASSIGN_OR_RETURN(const PointCloud got, std::move(read));
    std::size_t at = 0;
    for (const CopcNode& n : fresh) {
      auto one = std::make_shared<PointCloud>(empty_like(got));
      append_points(*one, got, at, at + n.points);
      at += n.points;
      held_[n.key] = std::move(one);
    }
    decoded += fresh.size();
  }
  // The set in walk order (as read_copc_shown reads them: the same cloud).
  auto set = std::make_shared<CopcSet>();
  set->tolerance_px = tolerance_px;
  std::size_t points = 0;
  set->read.info = r.info();
  set->read.up = options_.up;
  for (const CopcShownNode& n : wanted)
    if (keep.count(n.node.key)) {
      set->keys.push_back(n.node.key);
      set->read.nodes.push_back(n.node);
      points += n.node.points;
    }
  {
    std::lock_guard lock(mutex_);
    if (newest_ && newest_->keys == set->keys) return ok_status();  // the same nodes: nothing new for the frame
  }
  const PointCloud& any = *held_.begin()->second;
  set->cloud = empty_like(any);
  set->cloud.origin = origin_;
  set->cloud.reserve(points);
  for (const CopcKey& k : set->keys) {
    const PointCloud& c = *held_.at(k);
    append_points(set->cloud, c, 0, c.size());
  }
  finish_set_color(set->cloud);
  CopcReadStats& s = set->stats;
  s.nodes_read = set->keys.size();
  s.nodes = r.decoder().chunks().size();
  s.points_read = set->cloud.size();
  s.points = std::size_t(r.header().count);
  s.pages_read = r.pages_read();
  s.depth = int(r.deepest_level());
  for (const CopcKey& k : set->keys) s.depth_read = std::max(s.depth_read, int(k.level));
  s.spacing = r.info().spacing;
  if (remote_) {
    s.bytes_fetched = remote_->stats().bytes_received;
    s.file_bytes = remote_->size();
  }
  set->nodes_wanted = wanted.size();
  set->nodes_decoded = decoded;
  for (const auto& [k, c] : held_) set->held_points += c->size();
  std::function<void(CopcSet&)> finish;
  {
    std::lock_guard lock(mutex_);
    finish = finish_;
  }
  if (finish) finish(*set);  // (none yet for open's first set: the frame makes that one)
  set->load_ms = set->stats.load_ms = ms_since(t0);
  std::lock_guard lock(mutex_);
  set->serial = ++published_;
  newest_ = std::move(set);
  return ok_status();
}

CopcLiveSource::CopcLiveSource(std::unique_ptr<CopcLoader> loader, const ColorPolicy& policy)
    : FrameSource(policy), loader_(std::move(loader)) {
  loader_->set_finish([this](CopcSet& set) { make_ready(set); });
}

CopcLiveSource::~CopcLiveSource() { loader_.reset(); }

void CopcLiveSource::prepare_ahead(const FrameRecipe& recipe) {
  {
    std::lock_guard lock(recipe_mutex_);
    recipe_ = recipe;
    ++recipe_serial_;
  }
  // The nodes follow the renderer's tolerance (the window's [ and ] keys make a new recipe):
  // the set chosen at it, made ready by this recipe, set above first.
  loader_->set_tolerance(recipe.lod.view.tolerance_px);
}

void CopcLiveSource::make_ready(CopcSet& set) {
  std::optional<FrameRecipe> recipe;
  std::size_t serial = 0;
  {
    std::lock_guard lock(recipe_mutex_);
    recipe = recipe_;
    serial = recipe_serial_;
  }
  if (!recipe) return;
  StatusOr<ReadyFrame> made =
      make_ready_frame(set.cloud, *recipe, &set.read);  // (an error: the frame meets it loading the set itself)
  if (!made.ok()) return;
  set.ready = std::make_shared<const ReadyFrame>(std::move(made).value());
  set.ready_recipe = serial;
}

std::shared_ptr<const ReadyFrame> CopcLiveSource::take_ready() {
  std::shared_ptr<const CopcSet> set = loader_->newest();
  if (!set->ready || (loaded_ && set->serial == loaded_->serial)) return nullptr;
  {
    std::lock_guard lock(recipe_mutex_);
    if (set->ready_recipe != recipe_serial_) return nullptr;  // made by a recipe since replaced
  }
  loaded_ = std::move(set);
  return loaded_->ready;
}

StatusOr<PointCloud> CopcLiveSource::load(std::size_t f, StageTimer& timer) {
  static_cast<void>(f);
  loaded_ = loader_->newest();
  PointCloud cloud = timer.time("load", [&] { return loaded_->cloud; });
  const CopcReadStats& s = loaded_->stats;
  if (progress_)
    progress_(
        "reading " + loader_->path() + " (COPC: " + std::to_string(s.nodes_read) + " of " + std::to_string(s.nodes) + " nodes, " +
            std::to_string(s.points_read) + " of " + std::to_string(s.points) + " points" +
            (s.file_bytes > 0 ? ", " + std::to_string(s.bytes_fetched) + " of " + std::to_string(s.file_bytes) + " bytes fetched"
                              : "") +
            ")",
        s.points_read, s.points_read);
  PX_RETURN_IF_ERROR(complete(cloud, loader_->path(), timer));
  return cloud;
}

std::optional<CopcReadStats> CopcLiveSource::copc_read() const {
  if (!loaded_) return std::nullopt;
  return loaded_->stats;
}

bool CopcLiveSource::updated() const { return loaded_ && loader_->newest()->serial != loaded_->serial; }

std::string CopcLiveSource::take_notice() {
  const Status s = loader_->take_error();
  return s.ok() ? std::string() : s.message() + " (the nodes loaded before stay)";
}

}  // namespace px
