#include "engine/pipeline/run_job.h"

#include <chrono>

#include <spdlog/spdlog.h>

#include "engine/io/read_scan.h"
#include "engine/pipeline/detect_output.h"

namespace symscan {

Status JobSpec::Validate() const {
  SYMSCAN_RETURN_IF_ERROR(read.Validate());
  return kind == JobKind::kDetect ? detect.Validate() : detect.features.Validate();
}

namespace {

StatusOr<JobOutcome> RunJobNamed(const std::string& input_path, const JobSpec& spec, const std::string& out_dir,
                                 Progress& progress) {
  JobOutcome out;
  out.kind = spec.kind;
  progress.start("read");
  const auto t0 = std::chrono::steady_clock::now();
  SYMSCAN_ASSIGN_OR_RETURN(ScanData scan, ReadScan(input_path, spec.read));
  progress.end();
  const std::string name = spec.input_name.empty() ? input_path : spec.input_name;
  out.info.input_path = name;
  out.info.format = scan.format;
  out.info.input_points = scan.cloud.size();
  out.info.dropped_non_finite = scan.dropped_non_finite;
  out.info.frame = spec.output_frame;
  out.info.read_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (scan.dropped_non_finite > 0) spdlog::warn("{}: dropped {} points with NaN/Inf coordinates", name, scan.dropped_non_finite);
  if (scan.cloud.empty() && !scan.mesh) {
    return InvalidArgumentError(name + " contains no usable points (" + std::to_string(scan.declared_points) +
                                " declared, " + std::to_string(scan.dropped_non_finite) + " non-finite)");
  }
  if (progress.was_interrupted()) return CancelledError("RunJob: stopped");
  if (spec.kind == JobKind::kFeatures) {
    SYMSCAN_ASSIGN_OR_RETURN(out.features, RunFeatures(std::move(scan), spec.detect.features, progress));
    SYMSCAN_RETURN_IF_ERROR(WriteFeaturesOutput(out_dir, *out.features, out.info));
  } else {
    SYMSCAN_ASSIGN_OR_RETURN(out.detect, RunDetect(std::move(scan), spec.detect, progress));
    SYMSCAN_RETURN_IF_ERROR(WriteDetectOutput(out_dir, *out.detect, spec.detect, out.info));
  }
  return out;
}

}  // namespace

StatusOr<JobOutcome> RunJob(const std::string& input_path, const JobSpec& spec, const std::string& out_dir,
                            Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(spec.Validate());
  StatusOr<JobOutcome> out = RunJobNamed(input_path, spec, out_dir, progress);
  if (out.ok() || spec.input_name.empty() || spec.input_name == input_path) return out;
  // Messages name the input as its owner knows it (the server stores uploads under ids).
  std::string m = out.status().message();
  for (std::size_t at = m.find(input_path); at != std::string::npos; at = m.find(input_path, at + spec.input_name.size()))
    m.replace(at, input_path.size(), spec.input_name);
  return Status(out.status().code(), m);
}

}  // namespace symscan
