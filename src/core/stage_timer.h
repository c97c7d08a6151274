// Wall-clock timing of named pipeline stages, in the order they ran (report.json "stages").
#pragma once

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace px {

// Milliseconds from t0 to now.
inline double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

class StageTimer {
 public:
  // Runs f() and records its duration under name (accumulates when name repeats).
  template <typename F>
  decltype(auto) time(const std::string& name, F&& f) {
    auto t0 = std::chrono::steady_clock::now();
    struct Record {
      StageTimer* self; const std::string& name; std::chrono::steady_clock::time_point t0;
      ~Record() { self->add(name, ms_since(t0)); }
    } record{this, name, t0};
    return f();
  }
  void add(const std::string& name, double ms) {
    for (auto& s : stages_) if (s.first == name) { s.second += ms; return; }
    stages_.emplace_back(name, ms);
  }
  // Every stage of other, in its order, added to this one's.
  void add(const StageTimer& other) {
    for (const auto& [name, ms] : other.stages_) add(name, ms);
  }
  double ms(const std::string& name) const {
    for (const auto& s : stages_) if (s.first == name) return s.second;
    return 0.0;
  }
  // Forgets every stage (keeping the memory: a frame loop that clears it allocates nothing).
  void clear() { stages_.clear(); }
  const std::vector<std::pair<std::string, double>>& stages() const { return stages_; }

 private:
  std::vector<std::pair<std::string, double>> stages_;
};

}  // namespace px
