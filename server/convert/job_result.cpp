#include "server/convert/job_result.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "server/uploads/sha256.h"

namespace symscan::server {
namespace {

StatusOr<std::string> ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("BuildStoredResult: cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void AddTimings(const std::vector<StageTiming>& timings, v1::Manifest& m) {
  for (const StageTiming& t : timings) {
    auto* x = m.add_timings();
    x->set_stage(t.stage);
    x->set_seconds(t.seconds);
  }
}

void SetTransform(const RigidTransform& t, google::protobuf::RepeatedField<double>* out) {
  for (double v : t.RowMajor()) out->Add(v);
}

}  // namespace

StatusOr<v1::StoredResult> BuildStoredResult(const JobOutcome& outcome, const v1::Job& job, const std::string& out_dir) {
  v1::StoredResult r;
  v1::Manifest& m = *r.mutable_manifest();
  m.set_kind(outcome.kind == JobKind::kDetect ? v1::JOB_KIND_DETECT : v1::JOB_KIND_FEATURES);
  *m.mutable_parameters() = job.parameters();
  const PointCloud* cloud = nullptr;
  if (outcome.detect) {
    const DetectResult& d = *outcome.detect;
    cloud = &d.features.cloud;
    SYMSCAN_ASSIGN_OR_RETURN(*m.mutable_result_json(), ReadText(out_dir + "/result.json"));
    m.set_symmetries(d.detection.symmetries.size());
    m.set_labelled_points(d.features.cloud.size());
    m.set_relations(d.detection.relations.size());
    AddTimings(d.features.timings, m);
    AddTimings(d.timings, m);
    for (const std::string& w : d.features.warnings) m.add_warnings(w);
    std::uint64_t instances = 0;
    for (std::size_t s = 0; s < d.detection.symmetries.size(); ++s) {
      const DetectedSymmetry& sym = d.detection.symmetries[s];
      v1::Instances& is = *r.add_symmetries();
      is.set_symmetry(static_cast<std::uint32_t>(s));
      is.set_score(sym.score);
      for (std::size_t i = 0; i < sym.instances.size(); ++i) {
        v1::Instance& x = *is.add_instances();
        x.set_id(static_cast<std::uint32_t>(i));
        SetTransform(sym.instances[i], x.mutable_transform());
        x.set_reflection(sym.instances[i].is_reflection());
        x.set_points(i < sym.instance_points.size() ? sym.instance_points[i] : 0);
      }
      instances += sym.instances.size();
      r.add_urshape_points(sym.urshape_points.size());
    }
    m.set_instances(instances);
    for (const SymmetryRelation& rel : d.detection.relations) {
      v1::Relation& x = *r.mutable_relations()->add_relations();
      SetTransform(rel.transform, x.mutable_transform());
      x.set_reflection(rel.transform.is_reflection());
      x.set_support(rel.support);
      x.set_symmetry(rel.symmetry);
    }
  } else if (outcome.features) {
    cloud = &outcome.features->cloud;
    SYMSCAN_ASSIGN_OR_RETURN(*m.mutable_stats_json(), ReadText(out_dir + "/stats.json"));
    AddTimings(outcome.features->timings, m);
    for (const std::string& w : outcome.features->warnings) m.add_warnings(w);
  } else {
    return InternalError("BuildStoredResult: the outcome has no result");
  }
  for (int i = 0; i < 3; ++i) m.add_origin(cloud->origin[i]);

  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(out_dir, ec))
    if (e.is_regular_file()) names.push_back(e.path().filename().string());
  if (ec) return InternalError("BuildStoredResult: cannot list " + out_dir + ": " + ec.message());
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    const bool ja = a.ends_with(".json"), jb = b.ends_with(".json");
    return ja != jb ? ja : a < b;
  });
  for (const std::string& n : names) {
    v1::ResultFile& f = *r.add_files();
    f.set_name(n);
    f.set_size(std::filesystem::file_size(out_dir + "/" + n, ec));
    SYMSCAN_ASSIGN_OR_RETURN(*f.mutable_sha256(), Sha256File(out_dir + "/" + n));
  }
  return r;
}

}  // namespace symscan::server
