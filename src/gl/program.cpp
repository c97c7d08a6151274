#include "gl/program.h"

#include <algorithm>
#include <cctype>
#include <sstream>

#include <epoxy/gl.h>

#include "gl/shaders.h"

namespace px {

GlProgram::~GlProgram() {
  if (id_) glDeleteProgram(id_);
}

GlProgram& GlProgram::operator=(GlProgram&& o) noexcept {
  if (this != &o) {
    if (id_) glDeleteProgram(id_);
    id_ = o.id_;
    declared_ = std::move(o.declared_);
    o.id_ = 0;
  }
  return *this;
}

int GlProgram::uniform(const char* name) const {
  const GLint loc = glGetUniformLocation(id_, name);
  if (loc < 0 && std::find(declared_.begin(), declared_.end(), name) == declared_.end()) panic(__FILE__, __LINE__, name);
  return loc;
}

void GlProgram::use() const { glUseProgram(id_); }

void GlProgram::set(const char* name, int v) const { glProgramUniform1i(id_, uniform(name), v); }
void GlProgram::set(const char* name, unsigned v) const { glProgramUniform1ui(id_, uniform(name), v); }
void GlProgram::set(const char* name, float v) const { glProgramUniform1f(id_, uniform(name), v); }
void GlProgram::set(const char* name, int x, int y) const { glProgramUniform2i(id_, uniform(name), x, y); }
void GlProgram::set(const char* name, float x, float y) const { glProgramUniform2f(id_, uniform(name), x, y); }
void GlProgram::set(const char* name, const std::array<int, 4>& v) const { glProgramUniform4iv(id_, uniform(name), 1, v.data()); }
void GlProgram::set(const char* name, double v) const { glProgramUniform1d(id_, uniform(name), v); }
void GlProgram::set(const char* name, std::span<const double> v) const {
  glProgramUniform1dv(id_, uniform(name), GLsizei(v.size()), v.data());
}

namespace {

// Digits at s[i...], advancing i; -1 when there are none.
int read_number(const std::string& s, std::size_t& i) {
  const std::size_t start = i;
  int n = 0;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])) && i - start < 9) n = n * 10 + (s[i++] - '0');
  return i == start ? -1 : n;
}

bool skip(const std::string& s, std::size_t& i, char c) {
  if (i >= s.size() || s[i] != c) return false;
  ++i;
  return true;
}

bool ident_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

}  // namespace

std::vector<std::string> declared_uniforms(const std::string& source) {
  // The source without its comments (a comment's "uniform" declares nothing).
  std::string text;
  for (std::size_t i = 0; i < source.size();) {
    if (source.compare(i, 2, "//") == 0) i = std::min(source.size(), source.find('\n', i));
    else if (source.compare(i, 2, "/*") == 0) {
      const std::size_t close = source.find("*/", i + 2);
      i = close == std::string::npos ? source.size() : close + 2;
    }
    else text += source[i++];
  }
  std::vector<std::string> names;
  for (std::size_t at = text.find("uniform"); at != std::string::npos; at = text.find("uniform", at + 1)) {
    const std::size_t after = at + 7;
    if ((at > 0 && ident_char(text[at - 1])) || (after < text.size() && ident_char(text[after]))) continue;
    const std::size_t end = text.find_first_of(";{", after);
    if (end == std::string::npos || text[end] == '{') continue;  // (a block: its members are not set by name here)
    // "TYPE a[2] = x, b": declarators split at the commas outside brackets; each one's name is
    // its last identifier before its size or initialiser.
    std::string declarator;
    int depth = 0;
    const auto take = [&] {
      const std::size_t cut = std::min(declarator.find('['), declarator.find('='));
      const std::string head = declarator.substr(0, cut);
      std::size_t e = head.size();
      while (e > 0 && !ident_char(head[e - 1])) --e;
      std::size_t b = e;
      while (b > 0 && ident_char(head[b - 1])) --b;
      if (e > b) names.push_back(head.substr(b, e - b));
      declarator.clear();
    };
    for (std::size_t i = after; i < end; ++i) {
      const char c = text[i];
      depth += (c == '(' || c == '[') - (c == ')' || c == ']');
      if (c == ',' && depth == 0) take();
      else declarator += c;
    }
    take();
  }
  return names;
}

std::string map_shader_log(const std::string& name, const std::string& log, int inserted) {
  // Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C1008: ...". The source string is 0
  // (one string per shader).
  const auto file_line = [&](int driver_line) {
    // Line 1 is the file's #version; the inserted lines follow it.
    const int line = driver_line <= 1 ? driver_line : std::max(1, driver_line - inserted);
    return "shaders/" + name + ":" + std::to_string(line);
  };
  std::istringstream in(log);
  std::string line, out;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::size_t i = line.find_first_not_of(" \t");
    if (i == std::string::npos) continue;
    std::string mapped = "shaders/" + name + ": " + line.substr(i);
    if (skip(line, i, '0')) {
      std::size_t j = i;
      int at = -1, col = -1;
      if (skip(line, j, ':') && (at = read_number(line, j)) >= 0 && skip(line, j, '(') && (col = read_number(line, j)) >= 0 &&
          skip(line, j, ')') && skip(line, j, ':')) {
        mapped = file_line(at) + ":" + std::to_string(col) + ":" + line.substr(j);  // Mesa
      } else if (j = i; skip(line, j, '(') && (at = read_number(line, j)) >= 0 && skip(line, j, ')')) {
        while (j < line.size() && line[j] == ' ') ++j;
        if (skip(line, j, ':')) mapped = file_line(at) + ":" + line.substr(j);  // NVIDIA
      }
    }
    if (!out.empty()) out += "; ";
    out += mapped;
  }
  return out.empty() ? "shaders/" + name + ": failed with no message from the driver" : out;
}

StatusOr<GlProgram> compile_compute(const std::string& name, const std::string& source, const std::vector<std::string>& defines) {
  const std::size_t eol = source.find('\n');
  if (source.rfind("#version", 0) != 0 || eol == std::string::npos)
    return Status::error("shaders/" + name + ":1: the first line must be #version");
  std::string text = source.substr(0, eol + 1);
  for (const std::string& d : defines) {
    if (d.rfind("GL_", 0) == 0) text += "#extension " + d + " : require\n";
    else text += "#define " + d + "\n";
  }
  text += source.substr(eol + 1);
  const GLuint shader = glCreateShader(GL_COMPUTE_SHADER);
  const char* src = text.c_str();
  glShaderSource(shader, 1, &src, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  const auto log_of = [](GLuint obj, bool program) {
    GLint n = 0;
    program ? glGetProgramiv(obj, GL_INFO_LOG_LENGTH, &n) : glGetShaderiv(obj, GL_INFO_LOG_LENGTH, &n);
    std::string log(std::size_t(std::max(n, 1)), '\0');
    program ? glGetProgramInfoLog(obj, n, nullptr, log.data()) : glGetShaderInfoLog(obj, n, nullptr, log.data());
    log.resize(log.find('\0') == std::string::npos ? log.size() : log.find('\0'));
    return log;
  };
  if (!ok) {
    const std::string log = log_of(shader, false);
    glDeleteShader(shader);
    std::string variant;  // (the lines inserted after #version, which a driver may blame)
    for (const std::string& d : defines) variant += (variant.empty() ? " (with " : ", ") + d;
    if (!variant.empty()) variant += ")";
    return Status::error("GL backend: shader does not compile" + variant + ": " + map_shader_log(name, log, int(defines.size())));
  }
  GlProgram program(glCreateProgram(), declared_uniforms(source));
  glAttachShader(program.id(), shader);
  glLinkProgram(program.id());
  glDeleteShader(shader);  // freed with the program
  glGetProgramiv(program.id(), GL_LINK_STATUS, &ok);
  if (!ok)
    return Status::error("GL backend: shaders/" + name +
                         " does not link: " + map_shader_log(name, log_of(program.id(), true), int(defines.size())));
  return program;
}

StatusOr<GlProgram> compile_builtin(const std::string& name, const std::vector<std::string>& defines) {
  const char* source = compute_shader_source(name.c_str());
  if (!source) return Status::error("GL backend: no built-in shader shaders/" + name);
  return compile_compute(name, source, defines);
}

}  // namespace px
