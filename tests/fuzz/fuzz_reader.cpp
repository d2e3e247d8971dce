// libFuzzer target for one reader, chosen at compile time by SYMSCAN_FUZZ_READER
// (ply, pcd, las, xyz, obj, off, stl). Built with -DSYMSCAN_FUZZ=ON and clang.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "engine/io/las_reader.h"
#include "engine/io/mesh_readers.h"
#include "engine/io/pcd_reader.h"
#include "engine/io/ply_reader.h"
#include "engine/io/xyz_reader.h"

#define SYMSCAN_STR2(x) #x
#define SYMSCAN_STR(x) SYMSCAN_STR2(x)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view d(reinterpret_cast<const char*>(data), size);
  symscan::ReadOptions o;
  o.max_points = 1'000'000;  // keep each input cheap; the limit itself is part of what is tested
  o.max_faces = 1'000'000;
  o.keep_extra_properties = true;
  const std::string_view which = SYMSCAN_STR(SYMSCAN_FUZZ_READER);
  if (which == "ply") (void)symscan::ReadPly(d, "fuzz.ply", o);
  else if (which == "pcd") (void)symscan::ReadPcd(d, "fuzz.pcd", o);
  else if (which == "las") (void)symscan::ReadLas(d, "fuzz.las", o);
  else if (which == "xyz") {
    (void)symscan::ReadXyz(d, "fuzz.xyz", false, o);
    (void)symscan::ReadXyz(d, "fuzz.pts", true, o);
  } else if (which == "obj") (void)symscan::ReadObj(d, "fuzz.obj", o);
  else if (which == "off") (void)symscan::ReadOff(d, "fuzz.off", o);
  else if (which == "stl") (void)symscan::ReadStl(d, "fuzz.stl", o);
  return 0;
}
