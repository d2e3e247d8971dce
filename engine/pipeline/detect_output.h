// WriteDetectOutput: the output contract of `symscan detect INPUT --out DIR` (identical over
// the service):
//   DIR/result.json       format "symscan.result/1": input, effective parameters, symmetries
//                          (urshape file, instances with row-major 4x4 transforms urshape ->
//                          input coordinates minus origin, reflection flags, point counts),
//                          relations, timings, peak memory
//   DIR/labels.ply         one vertex per input point (non-finite ones excluded), input order:
//                          float x y z, int symmetry, int instance (-1 = none)
//   DIR/urshape_<id>.ply   urshape points with normals, urshape coordinates
//   DIR/reconstructed.ply  with --reconstruct
#pragma once

#include <string>

#include "engine/io/json.h"
#include "engine/pipeline/detect_pipeline.h"
#include "engine/pipeline/features_output.h"

namespace symscan {

Json DetectResultJson(const DetectResult& result, const DetectOptions& options, const FeaturesOutputInfo& info);

Status WriteDetectOutput(const std::string& dir, const DetectResult& result, const DetectOptions& options,
                         const FeaturesOutputInfo& info);

}  // namespace symscan
