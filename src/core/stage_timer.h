// Wall-clock timing of named pipeline stages, in the order they ran (report.json "stages").
#pragma once

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace px {

class StageTimer {
 public:
  // Runs f() and records its duration under name (accumulates when name repeats).
  template <typename F>
  decltype(auto) time(const std::string& name, F&& f) {
    auto t0 = std::chrono::steady_clock::now();
    struct Record {
      StageTimer* self; const std::string& name; std::chrono::steady_clock::time_point t0;
      ~Record() { self->add(name, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()); }
    } record{this, name, t0};
    return f();
  }
  void add(const std::string& name, double ms) {
    for (auto& s : stages_) if (s.first == name) { s.second += ms; return; }
    stages_.emplace_back(name, ms);
  }
  const std::vector<std::pair<std::string, double>>& stages() const { return stages_; }

 private:
  std::vector<std::pair<std::string, double>> stages_;
};

}  // namespace px
