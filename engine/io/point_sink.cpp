#include "engine/io/point_sink.h"

#include <cmath>

namespace symscan::io_internal {

PointSink::PointSink(const ReadOptions& options, std::string reader_name, std::string file_name)
    : options_(options), reader_name_(std::move(reader_name)), file_name_(std::move(file_name)) {
  if (options_.origin) {
    cloud_.origin = *options_.origin;
    origin_fixed_ = true;
  }
}

void PointSink::SuggestOrigin(const Eigen::Vector3d& c) {
  if (origin_fixed_ || !c.allFinite()) return;
  if (c.cwiseAbs().maxCoeff() >= options_.auto_origin_threshold) cloud_.origin = c.array().round().matrix();
  origin_fixed_ = true;
}

void PointSink::Reserve(std::size_t n, bool normals, bool intensity, bool colors) {
  cloud_.positions.reserve(n);
  if (normals) cloud_.normals.reserve(n);
  if (intensity) cloud_.intensity.reserve(n);
  if (colors) cloud_.colors.reserve(n);
}

bool PointSink::Add(std::size_t record, const Eigen::Vector3d& xyz, const Eigen::Vector3d* normal,
                    const float* intensity, const std::array<std::uint8_t, 3>* color) {
  const bool finite = xyz.allFinite() && (normal == nullptr || normal->allFinite());
  if (!finite) {
    if (options_.non_finite == NonFinitePolicy::kReject) {
      status_ = InvalidArgumentError(reader_name_ + ": non-finite coordinate or normal in record " +
                                     std::to_string(record) + " of " + file_name_ +
                                     " (non_finite policy is 'reject')");
      return false;
    }
    if (dropped_++ == 0) {
      // From the first drop on, kept points record their file record.
      source_index_.resize(cloud_.positions.size());
      for (std::size_t i = 0; i < source_index_.size(); ++i) source_index_[i] = i;
    }
    if (track_index_map_) index_map_.push_back(-1);
    return true;
  }
  if (dropped_ > 0) source_index_.push_back(record);
  if (!origin_fixed_) SuggestOrigin(xyz);
  if (track_index_map_) index_map_.push_back(static_cast<std::int64_t>(cloud_.positions.size()));
  cloud_.positions.emplace_back((xyz - cloud_.origin).cast<float>());
  if (normal != nullptr) {
    Eigen::Vector3f n = normal->cast<float>();
    const float len = n.norm();
    cloud_.normals.push_back(len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::Zero());
  }
  if (intensity != nullptr) cloud_.intensity.push_back(*intensity);
  if (color != nullptr) cloud_.colors.push_back(*color);
  return true;
}

Status CheckDeclaredCount(const std::string& reader, const std::string& file, const char* what,
                          std::uint64_t declared, std::uint64_t limit, std::uint64_t available_bytes,
                          std::uint64_t min_record_bytes) {
  if (declared > limit) {
    return ResourceExhaustedError(reader + ": " + file + " declares " + std::to_string(declared) + " " + what +
                                  ", more than the limit of " + std::to_string(limit));
  }
  if (min_record_bytes > 0 && declared > available_bytes / min_record_bytes) {
    return DataLossError(reader + ": " + file + " declares " + std::to_string(declared) + " " + what +
                         " but only " + std::to_string(available_bytes) +
                         " bytes follow the header (truncated file or lying header)");
  }
  return Status::Ok();
}

Status RemapFaces(const std::string& reader, const std::string& file,
                  const std::vector<std::int64_t>* index_map, std::size_t vertex_count,
                  std::vector<std::array<std::uint32_t, 3>>& faces) {
  std::size_t out = 0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    std::array<std::uint32_t, 3> t = faces[f];
    bool keep = true;
    for (auto& v : t) {
      const std::size_t limit = index_map ? index_map->size() : vertex_count;
      if (v >= limit) {
        return InvalidArgumentError(reader + ": face " + std::to_string(f) + " of " + file +
                                    " references vertex " + std::to_string(v) + " but there are only " +
                                    std::to_string(limit));
      }
      if (index_map) {
        const std::int64_t m = (*index_map)[v];
        if (m < 0) {
          keep = false;
          break;
        }
        v = static_cast<std::uint32_t>(m);
      }
    }
    if (keep && t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) faces[out++] = t;
  }
  faces.resize(out);
  return Status::Ok();
}

}  // namespace symscan::io_internal
