#include "gl/gl_prr.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include "splat/splat.h"

namespace px {
namespace {

// Bindings, as prr_bin.comp declares them (the points at 0 .. 7 and the segments at 8 are the
// backend's, splat.comp's).
enum BinBinding : unsigned { kCounts = 9, kAccN = 10, kAcc1 = 11, kAcc2 = 12, kAcc3 = 13, kList = 14, kBinCounts = 15 };

// prr_args.comp's words: the counts kept, then x y z of the listing and clear, of a full batch's
// retrace and of the last batch's (bytes).
constexpr std::size_t kListArgs = 16, kBatchArgs = 28, kLastArgs = 40, kArgsBytes = 52;

std::string mib(std::size_t b) { return std::to_string((b + (1 << 20) - 1) >> 20) + " MiB"; }

// The accumulators' empty value: no depth or colour yet (nearest), zero sums (average).
std::uint32_t initial(PrrColor color) { return color == PrrColor::Average ? 0u : 0xffffffffu; }

}  // namespace

Status GlPrr::init() {
  PX_ASSIGN_OR_RETURN(depth_, compile_builtin("prr_bin.comp", {"DEPTH_PASS"}));
  PX_ASSIGN_OR_RETURN(color_, compile_builtin("prr_bin.comp", {"COLOR_PASS"}));
  PX_ASSIGN_OR_RETURN(average_, compile_builtin("prr_bin.comp", {"AVERAGE"}));
  PX_ASSIGN_OR_RETURN(depth_counted_, compile_builtin("prr_bin.comp", {"DEPTH_PASS", "COUNTED"}));
  PX_ASSIGN_OR_RETURN(color_counted_, compile_builtin("prr_bin.comp", {"COLOR_PASS", "COUNTED"}));
  PX_ASSIGN_OR_RETURN(average_counted_, compile_builtin("prr_bin.comp", {"AVERAGE", "COUNTED"}));
  PX_ASSIGN_OR_RETURN(voxels_nearest_, compile_builtin("prr_voxels.comp"));
  PX_ASSIGN_OR_RETURN(voxels_average_, compile_builtin("prr_voxels.comp", {"AVERAGE"}));
  PX_ASSIGN_OR_RETURN(retrace_, compile_builtin("prr_retrace.comp"));
  PX_ASSIGN_OR_RETURN(clear_, compile_builtin("prr_clear.comp"));
  PX_ASSIGN_OR_RETURN(args_program_, compile_builtin("prr_args.comp"));
  return ok_status();
}

void GlPrr::bin(const PrrTable& t, PrrColor color, double supersample, std::size_t segments, std::size_t items) {
  bin_by(t, color, supersample, segments, items, nullptr);
}

void GlPrr::bin_counted(const PrrTable& t, PrrColor color, double supersample, const GlBuffer& counts) {
  bin_by(t, color, supersample, 0, 0, &counts);
}

void GlPrr::bin_by(const PrrTable& t, PrrColor color, double supersample, std::size_t segments, std::size_t items,
                   const GlBuffer* counts) {
  const PrrGrid& g = *t.grid;
  const std::size_t cells = std::size_t(g.nk) * std::size_t(g.nu) * std::size_t(g.nv);
  if (cells * 4 > max_block_ || cells > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error("GL backend: PRR's voxel grid (" + std::to_string(g.nu) + " x " + std::to_string(g.nv) + " x " +
                            std::to_string(g.nk) + " voxels, " + mib(cells * 4) +
                            " an accumulator) exceeds the driver's largest storage block (" + mib(max_block_) +
                            "); lower the supersampling (a coarser grid), or render on the CPU");
  // The table, when the workspace built a new one.
  if (t.builds != builds_ || t.columns.data() != workspace_table_ || !(g == grid_)) {
    columns_.reserve(t.columns.size_bytes());
    columns_.write(t.columns.data(), t.columns.size_bytes());
    rows_.reserve(t.rows.size_bytes());
    rows_.write(t.rows.data(), t.rows.size_bytes());
    builds_ = t.builds;
    workspace_table_ = t.columns.data();
    grid_ = g;
  }
  // The accumulators: every cell empty when they are made or the colour rule changes; after
  // that each frame's clear() empties what it wrote.
  const bool average = color == PrrColor::Average;
  bool made = false;
  for (std::size_t a = 0; a < 4; ++a) made |= acc_[a].reserve(a == 3 && !average ? 16 : cells * 4);
  made |= list_.reserve(cells * 4);
  if (made || cells > cells_ || mode_ != int(color)) {
    acc_[0].fill(0, acc_[0].capacity());
    for (std::size_t a = 1; a < 4; ++a) acc_[a].fill(initial(color), acc_[a].capacity());
    cells_ = cells;
    mode_ = int(color);
  }
  if (counts_.reserve(16)) counts_.fill(0, 16);
  if (items == 0 && !counts) return;
  counts_.bind(kCounts);
  if (counts) counts->bind(kBinCounts);
  for (std::size_t a = 0; a < 4; ++a) acc_[a].bind(kAccN + unsigned(a));
  list_.bind(kList);
  const double inv_s = t.S / supersample, inv_h = 1.0 / g.h, inv_dq = 1.0 / g.dq;  // (the CPU's bin's expressions)
  const unsigned n = std::min<unsigned>(groups(items, 64), 65535);
  const GlProgram* const passes[2] = {average ? (counts ? &average_counted_ : &average_) : (counts ? &depth_counted_ : &depth_),
                                      average ? nullptr : counts ? &color_counted_ : &color_};
  for (const GlProgram* p : passes) {
    if (!p) continue;
    p->use();
    if (!counts) {
      p->set("u_segments", unsigned(segments));
      p->set("u_items", unsigned(items));
    }
    p->set("u_inv_s", inv_s);
    p->set("u_inv_h", inv_h);
    p->set("u_inv_dq", inv_dq);
    p->set("u_u_origin", g.u_origin);
    p->set("u_v_origin", g.v_origin);
    p->set("u_q_origin", g.q_origin);
    p->set("u_nu", g.nu);
    p->set("u_nv", g.nv);
    p->set("u_nk", g.nk);
    if (counts) dispatch_indirect(*counts, 8, Visible::ToCopies);
    else dispatch(n, 1, 1, Visible::ToCopies);
  }
}

void GlPrr::list_voxels(const PrrTable& t, PrrColor color, std::size_t bound, std::size_t slots, std::size_t last) {
  if (bound * 16 > max_block_)
    throw std::length_error("GL backend: PRR's " + std::to_string(bound) + " occupied voxels (" + mib(bound * 16) +
                            ") exceed the driver's largest storage block (" + mib(max_block_) + "); the CPU any number");
  // The dispatches' sizes and the frame's counts, from the bin's counts on the GPU.
  args_.reserve(kArgsBytes);
  bind_in_order({&counts_, &args_});
  args_program_.use();
  args_program_.set("u_slots", unsigned(slots));
  args_program_.set("u_last", unsigned(last));
  dispatch(1, 1, 1, Visible::ToCommands);
  bound_ = bound;
  slots_ = slots;
  if (bound == 0) return;
  voxels_.reserve(bound * 16);
  bind_in_order({&counts_, &list_, &acc_[0], &acc_[1], &acc_[2], &acc_[3], &voxels_});
  const GlProgram& v = color == PrrColor::Average ? voxels_average_ : voxels_nearest_;
  v.use();
  v.set("u_nu", t.grid->nu);
  v.set("u_nv", t.grid->nv);
  dispatch_indirect(args_, kListArgs);
}

void GlPrr::retrace(const PrrTable& t, GlBuffer& keys, std::size_t slots) {
  if (bound_ == 0 || slots == 0) return;
  const PrrGrid& g = *t.grid;
  counts_.bind(0);
  voxels_.bind(6);
  columns_.bind(7);
  rows_.bind(8);
  keys.bind(10);
  const GlProgram& p = retrace_;
  p.use();
  p.set("u_nx", t.fine->views_x());
  p.set("u_nrow", unsigned(std::size_t(g.nk) * g.nv));
  p.set("u_fine", t.fine->lenses_x(), t.fine->lenses_y());
  dispatch_indirect(args_, slots == slots_ ? kBatchArgs : kLastArgs);
}

void GlPrr::clear(PrrColor color) {
  if (bound_ > 0) {
    bind_in_order({&counts_, &list_, &acc_[0], &acc_[1], &acc_[2], &acc_[3]});
    clear_.use();
    clear_.set("u_init", initial(color));
    clear_.set("u_average", color == PrrColor::Average ? 1 : 0);
    dispatch_indirect(args_, kListArgs, Visible::ToCopies);
  }
  counts_.fill(0, 16);
}

}  // namespace px
