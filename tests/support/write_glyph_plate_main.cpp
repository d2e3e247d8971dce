// Writes the small glyph plate of the service tests to a PLY file (for the Python client test).
#include <cstdio>

#include "engine/io/ply_writer.h"
#include "tests/support/glyph_plate.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: symscan_write_glyph_plate OUT.ply\n");
    return 2;
  }
  const auto plate = symscan::testing::GenerateGlyphPlate({.copies_per_type = 3, .spacing = 0.012, .seed = 3});
  const symscan::Status s = symscan::WritePly(argv[1], plate.cloud);
  if (!s.ok()) std::fprintf(stderr, "%s\n", s.ToString().c_str());
  return s.ok() ? 0 : 1;
}
