#include "render/method.h"
#include "render/render_settings.h"

namespace px {

const char* method_name(Method m) {
  switch (m) {
    case Method::Mvr: return "mvr";
    case Method::Mdibr: return "mdibr";
    case Method::MdibrNoHoles: return "mdibr-noholes";
    case Method::Dibr: return "dibr";
    case Method::MdibrPaper: return "mdibr-paper";
    case Method::Prr: return "prr";
  }
  return "?";
}

std::optional<Method> parse_method(const std::string& name) {
  for (Method m : kMethods)
    if (name == method_name(m)) return m;
  return std::nullopt;
}

std::string method_names() {
  std::string s;
  for (Method m : kMethods) s += (s.empty() ? "" : ", ") + std::string(method_name(m));
  return s;
}

const char* quality_name(WarpQuality q) { return q == WarpQuality::Fast ? "fast" : "high"; }

std::optional<WarpQuality> parse_quality(const std::string& name) {
  for (WarpQuality q : {WarpQuality::High, WarpQuality::Fast})
    if (name == quality_name(q)) return q;
  return std::nullopt;
}

std::size_t reference_count(Method m) {
  return !warps(m) ? 0 : m == Method::Dibr ? 1 : 4;
}

}  // namespace px
