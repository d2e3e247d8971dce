// WriteDetectOutput: the output contract of `symscan detect INPUT --out DIR` (identical over
// the service):
//   DIR/result.json       format "symscan.result/1": input, effective parameters, symmetries
//                          (urshape file, instances with row-major 4x4 transforms urshape ->
//                          input coordinates minus origin, reflection flags, point counts),
//                          relations, timings, peak memory
//   DIR/labels.ply         one vertex per input point (non-finite ones excluded), input order:
//                          x y z, colours, scalar_symmetry, scalar_instance (-1 = none), ...
//                          (docs/output-format.md)
//   DIR/urshape_<id>.ply   urshape points with normals, urshape coordinates
//   DIR/reconstructed.ply  with --reconstruct
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/io/json.h"
#include "engine/pipeline/detect_pipeline.h"
#include "engine/pipeline/features_output.h"

namespace symscan {

Json DetectResultJson(const DetectResult& result, const DetectOptions& options, const FeaturesOutputInfo& info);

Status WriteDetectOutput(const std::string& dir, const DetectResult& result, const DetectOptions& options,
                         const FeaturesOutputInfo& info);

// Per record of the input file (`records` of them, dropped records included), the symmetry
// (`instance` false) or instance label of the point it became, -1 for none. Scans only;
// INVALID_ARGUMENT for a mesh or when the result holds more points than `records`.
StatusOr<std::vector<std::int32_t>> LabelsPerRecord(const DetectResult& result, std::size_t records, bool instance);

}  // namespace symscan
