// Compute programs from the shaders built into the program (gl/shaders.h). Needs a current
// GlContext (gl/context.h). No GL header here: programs are plain GL names.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

#include "core/status.h"

namespace px {

// A linked compute program; deleted with the object. Move-only.
class GlProgram {
 public:
  GlProgram() = default;
  // `declared`: the uniforms its source declares (declared_uniforms), active or not.
  explicit GlProgram(unsigned id, std::vector<std::string> declared = {}) : id_(id), declared_(std::move(declared)) {}
  ~GlProgram();
  GlProgram(GlProgram&& o) noexcept : id_(o.id_), declared_(std::move(o.declared_)) { o.id_ = 0; }
  GlProgram& operator=(GlProgram&& o) noexcept;
  GlProgram(const GlProgram&) = delete;
  GlProgram& operator=(const GlProgram&) = delete;
  unsigned id() const { return id_; }
  // Makes it the program that dispatch() runs (glUseProgram).
  void use() const;
  // The location of a uniform: -1 for one its source declares but the driver's compiler
  // dropped as unused (drivers differ in what they drop: setting it does nothing, as GL
  // ignores location -1); a name the source does not declare is a bug (aborts).
  int uniform(const char* name) const;
  // Sets uniform `name` (glProgramUniform*: the program need not be in use) of the GLSL type
  // int, uint, float, ivec2, vec2, ivec4, double or an array of double. Any other C++ type
  // does not compile (no silent conversion picks another glProgramUniform).
  void set(const char* name, int v) const;
  void set(const char* name, unsigned v) const;
  void set(const char* name, float v) const;
  void set(const char* name, int x, int y) const;
  void set(const char* name, float x, float y) const;
  void set(const char* name, const std::array<int, 4>& v) const;
  void set(const char* name, double v) const;
  void set(const char* name, std::span<const double> v) const;  // double name[v.size()]
  template <typename T>
  void set(const char* name, T v) const = delete;

 private:
  unsigned id_ = 0;
  std::vector<std::string> declared_;
};

// The names of the uniforms a GLSL source declares (`uniform TYPE a;`, `uniform TYPE b[2], c;`,
// with any layout qualifier), whatever #if they stand under; uniform blocks are not names here.
std::vector<std::string> declared_uniforms(const std::string& source);

// Compiles and links `source` (the text of shaders/NAME: its first line `#version 450`) with
// `#define D` for each of defines inserted after that line. An error is one line per driver
// message, the driver's "0:LINE(COL)" or "0(LINE)" rewritten as "shaders/NAME:LINE" of the
// file (the inserted lines taken off).
StatusOr<GlProgram> compile_compute(const std::string& name, const std::string& source,
                                    const std::vector<std::string>& defines = {});

// The same for the built-in shaders/NAME.
StatusOr<GlProgram> compile_builtin(const std::string& name, const std::vector<std::string>& defines = {});

// The driver's log with its line numbers mapped back to shaders/NAME (for compile_compute;
// exposed for its test): `inserted` lines came after the file's first line.
std::string map_shader_log(const std::string& name, const std::string& log, int inserted);

}  // namespace px
