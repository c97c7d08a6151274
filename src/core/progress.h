// How far a long step has got, for progress lines: one type for every stage that reports it.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <utility>

namespace px {

// Told now and then that `done` of `total` units are finished (views rendered, points read or
// put in their cells; done <= total, the same units in one step's calls). Empty: nobody asks,
// and the step skips the call. Called on the calling thread unless the step's header says
// otherwise (render/sinks.h: the CPU's rendering threads). The caller knows what the step is
// and names it in its own line.
using Progress = std::function<void(std::size_t done, std::size_t total)>;

// Progress of a step that runs several named parts of its own (a source reading file after
// file, the passes over an out-of-core scan): the caller cannot know which part is running,
// so each call names it (`what`: "reading FILE", "bounds"). A part hands a plain Progress on
// with progress_of.
using StageProgress = std::function<void(const std::string& what, std::size_t done, std::size_t total)>;

// The Progress of part `what` of p (a copy of p: it may outlive it); empty where p is.
inline Progress progress_of(StageProgress p, std::string what) {
  if (!p) return {};
  return [p = std::move(p), what = std::move(what)](std::size_t done, std::size_t total) { p(what, done, total); };
}

}  // namespace px
