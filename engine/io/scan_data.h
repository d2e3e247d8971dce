// ScanData and ReadOptions: what every reader returns and takes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "engine/core/point_cloud.h"
#include "engine/core/status.h"
#include "engine/core/triangle_mesh.h"

namespace symscan {

// What to do with points whose coordinates (or normals) are NaN or infinite.
enum class NonFinitePolicy {
  kDrop,    // drop the point and count it in ScanData::dropped_non_finite
  kReject,  // fail the read with INVALID_ARGUMENT naming the first bad record
};

struct ReadOptions {
  NonFinitePolicy non_finite = NonFinitePolicy::kDrop;
  // Upper bound on the number of points (or vertices) a file may declare; larger files are
  // refused with RESOURCE_EXHAUSTED before any allocation. Range: >= 1.
  std::size_t max_points = 1'000'000'000;
  // Upper bound on the number of faces a mesh may declare.
  std::size_t max_faces = 1'000'000'000;
  // Absolute coordinates of the local frame's origin. When unset, the reader picks one:
  // the first finite point (or the LAS bounds centre) rounded to whole units if any of its
  // coordinates has magnitude >= `auto_origin_threshold`, else (0,0,0).
  std::optional<Eigen::Vector3d> origin;
  double auto_origin_threshold = 1.0e4;
  // PLY only: also return the other scalar vertex properties (labels, curvature, ...).
  bool keep_extra_properties = false;
  // INVALID_ARGUMENT naming the setting: max_points, max_faces >= 1; origin finite;
  // auto_origin_threshold finite and > 0 (engine/io/scan_data.cpp).
  Status Validate() const;
};

// What a LAS file's header, variable-length records and point records say beyond the points.
struct LasVlr {
  std::string user_id;
  int record_id = 0;
  std::uint64_t length = 0;  // payload bytes
  std::string description;
  bool extended = false;     // an EVLR (LAS 1.4)
};

struct LasInfo {
  int version_major = 1, version_minor = 0;
  int point_format = 0, record_length = 0;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones(), offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d header_min = Eigen::Vector3d::Zero(), header_max = Eigen::Vector3d::Zero();
  std::string system_identifier, generating_software;
  int creation_day = 0, creation_year = 0;
  bool wkt_crs_flag = false;  // global encoding bit 4: the CRS is WKT
  std::vector<LasVlr> vlrs;
  // "wkt" (LASF_Projection 2112), "geotiff" (34735) or "" (none), and the WKT text when given.
  std::string crs_kind, crs_wkt;
  std::vector<std::uint64_t> classification_counts;  // [class] = points, 32 or 256 entries
  std::vector<std::uint64_t> return_counts;          // [return number] = points, 8 or 16 entries
};

struct ScanData {
  PointCloud cloud;  // for meshes: the vertices (with their normals when the file has them)
  std::optional<TriangleMesh> mesh;
  // Format tag, e.g. "ply/binary_little_endian", "pcd/binary_compressed", "las/1.4/fmt6".
  std::string format;
  std::size_t declared_points = 0;
  std::size_t dropped_non_finite = 0;
  // Per point of `cloud`, its 0-based record index in the file; empty when no record was
  // dropped (then point i is record i).
  std::vector<std::uint64_t> source_index;
  std::optional<LasInfo> las;  // LAS inputs only
  // LAS inputs: per point of `cloud`, its classification (formats 0-5: the low 5 bits).
  std::vector<std::uint8_t> classification;
  // With ReadOptions::keep_extra_properties: name -> one value per kept point.
  std::vector<std::pair<std::string, std::vector<float>>> extra_properties;
};

}  // namespace symscan
