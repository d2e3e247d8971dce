#include "server/service/result_plan.h"

#include <bit>
#include <cstring>
#include <fstream>
#include <sstream>

#include "engine/io/read_scan.h"

namespace symscan::server {
namespace {

template <typename T>
void AppendLe(std::string& out, const T* data, std::size_t n) {
  static_assert(std::endian::native == std::endian::little, "packed chunks are little-endian");
  out.append(reinterpret_cast<const char*>(data), n * sizeof(T));
}

}  // namespace

StatusOr<ResultPlan> ResultPlan::Load(const std::string& result_dir, v1::ResultView view) {
  ResultPlan plan;
  plan.dir_ = result_dir;
  {
    std::ifstream in(result_dir + "/stored_result.pb", std::ios::binary);
    if (!in) return NotFoundError("the stored result of this job is missing (" + result_dir + ")");
    std::ostringstream ss;
    ss << in.rdbuf();
    if (!plan.stored_.ParseFromString(ss.str())) return DataLossError("the stored result in " + result_dir + " is corrupt");
  }
  const v1::StoredResult& s = plan.stored_;
  plan.entries_.push_back({Kind::kManifest});
  const bool files = view == v1::RESULT_VIEW_FILES || s.manifest().kind() == v1::JOB_KIND_FEATURES;
  if (files) {
    for (int f = 0; f < s.files_size(); ++f) {
      const std::uint64_t size = s.files(f).size();
      std::uint64_t off = 0;
      do {
        const std::uint64_t n = std::min<std::uint64_t>(kFileChunkBytes, size - off);
        plan.entries_.push_back({Kind::kFile, static_cast<std::uint32_t>(f), off, n});
        off += n;
      } while (off < size);
    }
  } else {
    for (int sym = 0; sym < s.symmetries_size(); ++sym) {
      const std::uint64_t n = sym < s.urshape_points_size() ? s.urshape_points(sym) : 0;
      std::uint64_t first = 0;
      do {
        const std::uint64_t c = std::min<std::uint64_t>(kUrshapeChunkPoints, n - first);
        plan.entries_.push_back({Kind::kUrshape, static_cast<std::uint32_t>(sym), first, c});
        first += c;
      } while (first < n);
      plan.entries_.push_back({Kind::kInstances, static_cast<std::uint32_t>(sym)});
    }
    const std::uint64_t n = s.manifest().labelled_points();
    for (std::uint64_t first = 0; first < n; first += kLabelChunkPoints)
      plan.entries_.push_back({Kind::kLabels, 0, first, std::min<std::uint64_t>(kLabelChunkPoints, n - first)});
    plan.entries_.push_back({Kind::kRelations});
  }
  return plan;
}

StatusOr<const ScanData*> ResultPlan::Cached(const std::string& file, bool labels) {
  if (cached_ && cached_name_ == file) return &*cached_;
  ReadOptions ro;
  ro.keep_extra_properties = labels;
  // Stored files hold absolute positions (OutputFrame::kInput); the stream sends them relative
  // to the job's origin, which the manifest carries.
  if (stored_.manifest().origin_size() == 3)
    ro.origin = Eigen::Vector3d(stored_.manifest().origin(0), stored_.manifest().origin(1), stored_.manifest().origin(2));
  SYMSCAN_ASSIGN_OR_RETURN(ScanData d, ReadScan(dir_ + "/out/" + file, ro));
  cached_ = std::move(d);
  cached_name_ = file;
  return &*cached_;
}

StatusOr<v1::ResultChunk> ResultPlan::Chunk(std::uint64_t index) {
  if (index >= entries_.size()) return InvalidArgumentError("chunk index " + std::to_string(index) + " is past the end");
  const Entry& e = entries_[index];
  v1::ResultChunk c;
  c.set_index(index);
  switch (e.kind) {
    case Kind::kManifest: {
      v1::Manifest& m = *c.mutable_manifest();
      m = stored_.manifest();
      *m.mutable_files() = stored_.files();
      m.set_total_chunks(entries_.size());
      break;
    }
    case Kind::kFile: {
      const v1::ResultFile& f = stored_.files(static_cast<int>(e.item));
      std::ifstream in(dir_ + "/out/" + f.name(), std::ios::binary);
      std::string data(e.count, '\0');
      if (!in || !in.seekg(static_cast<std::streamoff>(e.first)) || !in.read(data.data(), static_cast<std::streamsize>(e.count)))
        return DataLossError("result file " + f.name() + " is shorter than recorded (" + std::to_string(f.size()) + " bytes)");
      v1::FileChunk& fc = *c.mutable_file();
      fc.set_name(f.name());
      fc.set_offset(e.first);
      *fc.mutable_data() = std::move(data);
      break;
    }
    case Kind::kUrshape: {
      SYMSCAN_ASSIGN_OR_RETURN(const ScanData* d, Cached("urshape_" + std::to_string(e.item) + ".ply", false));
      if (d->cloud.size() < e.first + e.count) return DataLossError("urshape file of symmetry " + std::to_string(e.item) + " is short");
      v1::UrshapePoints& u = *c.mutable_urshape_points();
      u.set_symmetry(e.item);
      u.set_last(e.first + e.count == d->cloud.size());
      if (e.count == 0) break;
      AppendLe(*u.mutable_positions(), d->cloud.positions[e.first].data(), 3 * e.count);
      if (d->cloud.has_normals()) AppendLe(*u.mutable_normals(), d->cloud.normals[e.first].data(), 3 * e.count);
      break;
    }
    case Kind::kInstances:
      *c.mutable_instances() = stored_.symmetries(static_cast<int>(e.item));
      break;
    case Kind::kLabels: {
      SYMSCAN_ASSIGN_OR_RETURN(const ScanData* d, Cached("labels.ply", true));
      const std::vector<float>* sym = nullptr;
      const std::vector<float>* inst = nullptr;
      for (const auto& [name, v] : d->extra_properties) {
        if (name == "scalar_symmetry" || name == "symmetry") sym = &v;  // "symmetry": results stored by older versions
        if (name == "scalar_instance" || name == "instance") inst = &v;
      }
      if (!sym || !inst || d->cloud.size() < e.first + e.count) return DataLossError("labels.ply does not match the stored result");
      v1::Labels& l = *c.mutable_labels();
      l.set_first_point(e.first);
      AppendLe(*l.mutable_positions(), d->cloud.positions[e.first].data(), 3 * e.count);
      std::vector<std::int32_t> a(e.count), b(e.count);
      for (std::uint64_t i = 0; i < e.count; ++i) {
        a[i] = static_cast<std::int32_t>((*sym)[e.first + i]);
        b[i] = static_cast<std::int32_t>((*inst)[e.first + i]);
      }
      AppendLe(*l.mutable_symmetry(), a.data(), e.count);
      AppendLe(*l.mutable_instance(), b.data(), e.count);
      break;
    }
    case Kind::kRelations:
      *c.mutable_relations() = stored_.relations();
      break;
  }
  return c;
}

}  // namespace symscan::server
