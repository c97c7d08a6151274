// las_to_laz IN.las OUT.laz [--chunk N] [--tile K]: a LAS file of point format 0-3 compressed by
// io/laz_writer.h (tests/support/las_facts.h's las_to_laz), in chunks of N points (50,000),
// its records repeated K times (each copy shifted east): LAZ files of our own, for timing the
// decoder on a large file and for reading back with other tools (../shared/checks/laz_oracle.cjs).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "support/las_facts.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: las_to_laz IN.las OUT.laz [--chunk N] [--tile K]\n");
    return 2;
  }
  std::uint32_t chunk = 50000, tile = 1;
  for (int i = 3; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--chunk")) chunk = std::uint32_t(std::strtoul(argv[i + 1], nullptr, 10));
    else if (!std::strcmp(argv[i], "--tile")) tile = std::uint32_t(std::strtoul(argv[i + 1], nullptr, 10));
  }
  std::ifstream in(argv[1], std::ios::binary);
  const std::vector<char> las((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  px::StatusOr<std::vector<char>> laz = px::test::las_to_laz(las, chunk, tile < 1 ? 1 : tile);
  if (!laz.ok()) {
    std::fprintf(stderr, "%s: %s\n", argv[1], laz.status().message().c_str());
    return 1;
  }
  std::ofstream(argv[2], std::ios::binary).write(laz.value().data(), std::streamsize(laz.value().size()));
  return 0;
}
