// ../shared/data/laz/MANIFEST.tsv (what each file of the LAS, LAZ and COPC data covers) read
// for the tests: its rows as column -> value, a missing trailing field as "".
#pragma once

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace px::test {

inline std::vector<std::map<std::string, std::string>> laz_manifest(const std::string& data_dir) {
  std::ifstream in(data_dir + "/MANIFEST.tsv");
  std::vector<std::map<std::string, std::string>> rows;
  std::string line;
  std::vector<std::string> names;
  auto split = [](const std::string& s) {
    std::vector<std::string> v;
    std::stringstream ss(s);
    for (std::string f; std::getline(ss, f, '\t');) v.push_back(f);
    if (!s.empty() && s.back() == '\t') v.push_back("");
    return v;
  };
  if (!std::getline(in, line)) return rows;
  names = split(line);
  while (std::getline(in, line)) {
    const auto v = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < names.size(); ++i) row[names[i]] = i < v.size() ? v[i] : "";
    rows.push_back(row);
  }
  return rows;
}

}  // namespace px::test
