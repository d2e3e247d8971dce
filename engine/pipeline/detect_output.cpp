#include "engine/pipeline/detect_output.h"

#include <filesystem>

#include "engine/io/ply_writer.h"
#include "engine/pipeline/nothing_found.h"
#include "engine/visualize/render_points.h"

namespace symscan {
namespace {

Json Matrix(const RigidTransform& t) { return Json::ArrayOf(t.RowMajor()); }
Json Vec3(const Eigen::Vector3d& v) { return Json::ArrayOf(std::vector<double>{v.x(), v.y(), v.z()}); }

}  // namespace

Json DetectResultJson(const DetectResult& r, const DetectOptions& o, const FeaturesOutputInfo& info) {
  const FeaturesResult& f = r.features;
  // Transforms act on local coordinates (input minus origin); in the input frame they act on
  // the input's own: shift by -origin, transform, shift back.
  const bool input_frame = info.frame == OutputFrame::kInput;
  const RigidTransform to_input = RigidTransform::Translation(f.cloud.origin), to_local = RigidTransform::Translation(-f.cloud.origin);
  const auto to_frame = [&](const RigidTransform& t) { return input_frame ? to_input * t * to_local : t; };
  Json j = Json::MakeObject();
  j["format"] = "symscan.result/1";
  j["output_frame"] = input_frame ? "input" : "local";
  j["input"]["path"] = info.input_path;
  j["input"]["format"] = info.format;
  j["input"]["points"] = f.cloud.size();
  j["input"]["dropped_non_finite"] = info.dropped_non_finite;
  j["input"]["origin"] = Json::ArrayOf(std::vector<double>{f.cloud.origin.x(), f.cloud.origin.y(), f.cloud.origin.z()});
  Json& p = j["parameters"];
  p["epsilon_res"] = f.epsilon_res.value;
  p["epsilon_res_estimated"] = f.epsilon_res.estimated;
  p["epsilon_res_derivation"] = f.epsilon_res.derivation;
  p["epsilon_feat"] = f.epsilon_feat;
  p["fine_fallback_ratio"] = o.features.fine_fallback_ratio;
  p["thin_fallback_factor"] = o.features.thin_fallback_factor;
  p["noise_adapted_features"] = f.noise_adapted;
  if (f.line_probe.probed_points > 0) p["line_probe"] = LineProbeJson(f);
  p["normal_smoothing"] = o.features.normal_smoothing;
  p["normal_smoothing_neighbors"] = o.features.normal_smoothing_neighbors;
  p["normal_smoothing_max_angle"] = o.features.normal_smoothing_max_angle;
  p["corner_window_scale"] = o.features.lines.corner_window_scale;
  p["trace_rounds"] = o.features.lines.trace_rounds;
  p["trace_step"] = o.features.lines.trace_step;
  p["noisy_features_above_noise_res"] = o.features.noisy.above_noise_res;
  p["noisy_features_normal_smoothing"] = o.features.noisy.normal_smoothing;
  p["noisy_features_smoothing_neighbors"] = o.features.noisy.smoothing_neighbors;
  p["noisy_features_max_slippage_ratio"] = o.features.noisy.max_slippage_ratio;
  p["noisy_features_straight_curvature"] = o.features.noisy.straight_curvature;
  p["noisy_features_normal_flip_cos"] = o.features.noisy.normal_flip_cos;
  p["noisy_features_normal_smoothing_max_angle"] = o.features.noisy.normal_smoothing_max_angle;
  p["noisy_features_probe_fraction"] = o.features.noisy.probe_fraction;
  p["noisy_features_probe_block_feat"] = o.features.noisy.probe_block_feat;
  p["noisy_features_probe_min_samples"] = o.features.noisy.probe_min_samples;
  p["seed"] = o.features.seed;
  p["threads"] = o.features.threads;
  p["max_outer"] = o.symmetry.max_outer;
  p["min_points"] = o.symmetry.min_points;
  p["max_failed_rounds"] = o.symmetry.max_failed_rounds;
  p["search_failed_rounds"] = o.symmetry.search_failed_rounds;
  p["max_global_fraction"] = o.symmetry.max_global_fraction;
  p["early_completion"] = o.symmetry.early_completion;
  p["inner_trials"] = o.symmetry.inner.trials;
  p["candidates"] = o.symmetry.candidates.candidates;
  p["max_block_fraction"] = o.symmetry.candidates.max_block_fraction;
  p["min_growth_gain"] = o.symmetry.candidates.min_growth_gain;
  p["min_match_score"] = o.symmetry.inner.min_match_score;
  p["min_segment_weight"] = o.symmetry.inner.min_segment_weight;
  p["max_growth"] = o.symmetry.inner.max_growth;
  p["max_growth_segments"] = o.symmetry.inner.max_growth_segments;
  p["max_candidates_per_trial"] = o.symmetry.inner.max_candidates_per_trial;
  p["preempt_sample"] = o.symmetry.inner.preempt_sample;
  p["preempt_keep"] = o.symmetry.inner.preempt_keep;
  p["icl_iterations"] = o.symmetry.inner.icl_iterations;
  p["icl_max_samples"] = o.symmetry.inner.icl_max_samples;
  // Line queries consider the 4 nearest samples within 3 sigma + eps_feat (IclOptions::candidate_radius).
  p["line_candidate_radius"] = 3 * o.symmetry.inner.icl_sigma_res * f.epsilon_res.value + f.epsilon_feat;
  p["voxel_size"] = o.symmetry.validation.voxel_size_res * f.epsilon_res.value;
  p["max_normal_angle_deg"] = o.symmetry.validation.max_normal_angle_deg;
  p["reference_candidates"] = o.symmetry.validation.reference_candidates;
  p["relation_tolerance"] = o.symmetry.relation_tolerance_feat * f.epsilon_feat;
  p["relation_tolerance_feat"] = o.symmetry.relation_tolerance_feat;
  p["same_rotation_deg"] = o.symmetry.same_rotation_deg;
  p["completion_same_turn_deg"] = o.symmetry.completion.same_turn_deg;
  p["oriented_planes"] = o.symmetry.validation.oriented_planes;
  p["max_outlier_fraction"] = o.symmetry.validation.max_outlier_fraction;
  p["offset_spread"] = o.symmetry.validation.offset_spread;
  p["fit_spacing"] = o.symmetry.validation.fit_spacing_res * f.epsilon_res.value;
  p["seed_screen_fraction"] = o.symmetry.validation.seed_screen_fraction;
  p["min_feature_voxels"] = o.symmetry.validation.min_feature_voxels;
  p["min_feature_support"] = o.symmetry.validation.min_feature_support;
  p["min_feature_constraint"] = o.symmetry.validation.min_feature_constraint;
  p["score_exponent"] = o.symmetry.validation.score_exponent;
  p["lattice_rounds"] = o.symmetry.lattice.rounds;
  p["lattice_seeds"] = o.symmetry.lattice.seeds;
  p["lattice_steps"] = o.symmetry.lattice.steps;
  p["lattice_scan_alignment_iterations"] = o.symmetry.lattice.scan_alignment_iterations;
  p["mirror_rounds"] = o.symmetry.mirror.rounds;
  p["mirror_candidates"] = o.symmetry.mirror.candidates;
  p["mirror_mirrors_per_seed"] = o.symmetry.mirror.mirrors_per_seed;
  p["mirror_keep_disjoint"] = o.symmetry.mirror.keep_disjoint;
  p["lattice_keep_disjoint"] = o.symmetry.lattice.keep_disjoint;
  p["candidates_keep_disjoint"] = o.symmetry.candidates.keep_disjoint;
  p["candidates_disjoint_min_score_fraction"] = o.symmetry.candidates.disjoint_min_score_fraction;
  p["refinement_max_added_per_instance"] = o.symmetry.refinement.max_added_per_instance;
  p["mirror_merge_fraction"] = o.symmetry.mirror.merge_fraction;
  p["mirror_merge_min_contact"] = o.symmetry.mirror.merge_min_contact;
  p["mirror_min_support"] = o.symmetry.mirror.min_support;
  p["completion_line_scores"] = o.symmetry.completion.max_line_scores;
  p["completion_min_support"] = o.symmetry.completion.min_support;
  p["completion_coarse_alignment"] = o.symmetry.completion.coarse_alignment;
  p["completion_scan_alignment_iterations"] = o.symmetry.completion.scan_alignment_iterations;
  p["completion_scan_alignment_voxels"] = o.symmetry.completion.scan_alignment_voxels;
  p["completion_screen_voxels"] = o.symmetry.completion.screen_voxels;
  p["completion_screen_relax"] = o.symmetry.completion.screen_relax;
  p["completion_doubled_steps"] = o.symmetry.completion.doubled_steps;
  p["free_point_trees"] = o.symmetry.free_point_trees;
  p["gap_closing_reach_voxels"] = o.symmetry.gap_closing.reach_voxels;
  p["gap_closing_max_offset_res"] = o.symmetry.gap_closing.max_offset_res;
  p["gap_closing_max_normal_angle_deg"] = o.symmetry.gap_closing.max_normal_angle_deg;
  p["max_hole_fraction"] = o.symmetry.validation.max_hole_fraction;
  p["max_flat_steps"] = o.symmetry.validation.max_flat_steps;
  p["max_flat_bridge"] = o.symmetry.validation.max_flat_bridge;
  p["flat_radius_comp"] = o.symmetry.validation.flat_radius_comp;
  p["fill_max_ratio"] = o.symmetry.validation.fill_max_ratio;
  p["noise"] = f.sampling.noise;
  p["base_pair_distance"] = o.features.base_pair_distance * f.epsilon_feat;
  p["base_far_partners"] = o.features.bases.far_partners;
  {
    const GlobalReflectionOptions& g = o.global_reflections;
    Json& pg = p["global_reflections"];
    pg = Json::MakeObject();
    pg["enabled"] = g.enabled;
    pg["sample_points"] = g.sample_points;
    pg["grid_cells"] = g.grid_cells;
    pg["bin_deg"] = g.bin_deg;
    pg["bin_offset"] = g.bin_offset;
    pg["candidates"] = g.candidates;
    pg["iterations"] = g.iterations;
    pg["normal_tolerance_deg"] = g.normal_tolerance_deg;
    pg["land_tolerance_res"] = g.land_tolerance_res;
    pg["min_support"] = g.min_support;
    pg["min_pin"] = g.min_pin;
    pg["max_slide_res"] = g.max_slide_res;
    pg["max_centre_distance"] = g.max_centre_distance;
    pg["merge_deg"] = g.merge_deg;
    pg["merge_offset"] = g.merge_offset;
  }
  p["reconstruct"] = o.reconstruct;
  Json syms = Json::MakeArray();
  for (std::size_t s = 0; s < r.detection.symmetries.size(); ++s) {
    const DetectedSymmetry& d = r.detection.symmetries[s];
    Json js = Json::MakeObject();
    js["id"] = s;
    js["found_by"] = SymmetrySourceName(d.found_by);
    js["score"] = d.score;
    js["urshape_file"] = "urshape_" + std::to_string(s) + ".ply";
    js["urshape_points"] = d.urshape_points.size();
    js["urshape_voxels"] = d.urshape_voxels;
    js["filled_voxels"] = d.filled_voxels;
    Json inst = Json::MakeArray();
    for (std::size_t i = 0; i < d.instances.size(); ++i) {
      Json ji = Json::MakeObject();
      ji["id"] = i;
      ji["transform"] = Matrix(to_frame(d.instances[i]));
      ji["transform_local"] = Matrix(d.instances[i]);
      ji["reflection"] = d.instances[i].is_reflection();
      ji["points"] = d.instance_points[i];
      inst.push_back(std::move(ji));
    }
    js["instances"] = std::move(inst);
    js["refinement"]["added_by_bases"] = d.refinement.added_by_bases;
    js["refinement"]["added_by_prediction"] = d.refinement.added_by_prediction;
    js["refinement"]["added_by_lattice_steps"] = d.refinement.added_by_lattice;
    js["refinement"]["not_validated"] = d.refinement.not_validated;
    js["added_by_completion"] = d.added_by_completion;
    js["merged_mirror_finds"] = d.merged_mirror_finds;
    syms.push_back(std::move(js));
  }
  j["symmetries"] = std::move(syms);
  Json rel = Json::MakeArray();
  for (const auto& x : r.detection.relations) {
    Json jr = Json::MakeObject();
    jr["transform"] = Matrix(to_frame(x.transform));
    jr["transform_local"] = Matrix(x.transform);
    jr["reflection"] = x.transform.is_reflection();
    jr["support"] = x.support;
    jr["symmetry"] = x.symmetry;
    rel.push_back(std::move(jr));
  }
  j["relations"] = std::move(rel);
  Json& t = j["timings_s"];
  t = Json::MakeObject();
  double total = info.read_seconds;
  t["read"] = info.read_seconds;
  for (const auto& st : f.timings) t[st.stage] = st.seconds, total += st.seconds;
  for (const auto& st : r.timings) t[st.stage] = st.seconds, total += st.seconds;
  t["total"] = total;
  // Parts of symmetry_detection (already in the total).
  t["symmetry_detection.inner_loop"] = r.detection.inner_loop_s;
  t["symmetry_detection.validation"] = r.detection.validation_s;
  t["symmetry_detection.refinement"] = r.detection.refinement_s;
  t["symmetry_detection.completion"] = r.detection.completion_s;
  t["symmetry_detection.gap_closing"] = r.detection.gap_closing_s;
  j["peak_memory_mb"] = r.peak_memory_mb;
  j["warnings"] = Json::ArrayOf(r.features.warnings);
  Json gr = Json::MakeArray();
  for (const GlobalReflection& g : r.global_reflections.planes) {
    Json jg = Json::MakeObject();
    jg["normal"] = Vec3(g.normal);
    jg["offset"] = g.offset + (input_frame ? g.normal.dot(f.cloud.origin) : 0.0);
    jg["offset_local"] = g.offset;
    jg["support"] = g.support;
    jg["rms"] = g.rms;
    jg["slide"] = g.slide;
    jg["pin"] = g.pin;
    jg["axial"] = g.axial;
    if (g.axial) {
      jg["axis_point"] = Vec3(g.axis_point + (input_frame ? f.cloud.origin : Eigen::Vector3d::Zero()));
      jg["axis_direction"] = Vec3(g.axis_direction);
    }
    jg["transform"] = Matrix(to_frame(RigidTransform::PlaneReflection(g.normal, g.offset)));
    gr.push_back(std::move(jg));
  }
  j["global_reflections"] = std::move(gr);
  const DetectionFunnel& u = r.detection.funnel;
  Json& fu = j["funnel"];
  fu = Json::MakeObject();
  fu["bases"] = u.bases;
  fu["line_candidates"] = u.line_candidates;
  fu["validations"] = u.validations;
  fu["grew"] = u.grew;
  fu["evidence_rejected"] = u.evidence_rejected;
  fu["below_min_points"] = u.below_min_points;
  fu["largest_cover"] = u.largest_cover;
  fu["deferred_global"] = u.deferred_global;
  const std::string why = NothingFoundReason(r, o);
  j["nothing_found"] = why.empty() ? Json() : Json(why);
  return j;
}

Status WriteDetectOutput(const std::string& dir, const DetectResult& r, const DetectOptions& o, const FeaturesOutputInfo& info) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return InvalidArgumentError("WriteDetectOutput: cannot create directory " + dir + ": " + ec.message());
  const FeaturesResult& f = r.features;
  // labels.ply in input order: features.cloud is Z-ordered, input_index maps back.
  const std::size_t n = f.cloud.size();
  const bool mapped = f.input_index.size() == n && !f.from_mesh;
  const auto at = [&](std::size_t i) { return mapped ? f.input_index[i] : i; };
  PointCloud in_order;
  in_order.origin = f.cloud.origin;
  in_order.positions.resize(n);
  in_order.normals.resize(f.cloud.has_normals() ? n : 0);
  in_order.colors.resize(n);
  std::vector<std::int32_t> sym(n, -1), inst(n, -1), source(n, -1);
  std::vector<float> quality(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t dst = at(i);
    in_order.positions[dst] = f.cloud.positions[i];
    if (f.cloud.has_normals()) in_order.normals[dst] = f.cloud.normals[i];
    sym[dst] = r.detection.point_symmetry[i];
    inst[dst] = r.detection.point_instance[i];
    quality[dst] = static_cast<float>(sym[dst]);
    in_order.colors[dst] = LabelColor(sym[dst]);
  }
  // scalar_ names: CloudCompare loads only prefixed PLY properties as scalar fields; MeshLab
  // shows `quality`. The input's own attributes follow, under names no viewer mistakes for ours.
  std::vector<PlyProperty> columns = {{"scalar_symmetry", sym}, {"scalar_instance", inst}, {"quality", quality}};
  if (!f.from_mesh) {
    for (std::size_t k = 0; k < n; ++k)
      source[k] = static_cast<std::int32_t>(f.source_index.size() == n ? f.source_index[k] : k);
    columns.push_back({"scalar_input_index", source});
    if (f.cloud.has_intensity()) {
      std::vector<float> intensity(n);
      for (std::size_t i = 0; i < n; ++i) intensity[at(i)] = f.cloud.intensity[i];
      columns.push_back({"scalar_intensity", std::move(intensity)});
    }
    if (f.classification.size() == n)
      columns.push_back({"scalar_classification", std::vector<std::int32_t>(f.classification.begin(), f.classification.end())});
    if (f.cloud.has_colors()) {
      std::vector<std::int32_t> red(n), green(n), blue(n);
      for (std::size_t i = 0; i < n; ++i) {
        red[at(i)] = f.cloud.colors[i][0];
        green[at(i)] = f.cloud.colors[i][1];
        blue[at(i)] = f.cloud.colors[i][2];
      }
      columns.push_back({"scalar_input_red", std::move(red)});
      columns.push_back({"scalar_input_green", std::move(green)});
      columns.push_back({"scalar_input_blue", std::move(blue)});
    }
  }
  const bool absolute = info.frame == OutputFrame::kInput;
  SYMSCAN_RETURN_IF_ERROR(WritePly(dir + "/labels.ply", in_order, columns, {.write_intensity = false, .absolute = absolute}));
  for (std::size_t s = 0; s < r.detection.symmetries.size(); ++s) {
    const DetectedSymmetry& d = r.detection.symmetries[s];
    PointCloud u;
    u.origin = f.cloud.origin;
    for (auto idx : d.urshape_points) {
      u.positions.push_back(f.cloud.positions[idx]);
      u.normals.push_back(f.cloud.normals[idx]);
    }
    SYMSCAN_RETURN_IF_ERROR(WritePly(dir + "/urshape_" + std::to_string(s) + ".ply", u, {}, {.absolute = absolute}));
  }
  if (r.reconstructed) SYMSCAN_RETURN_IF_ERROR(WritePly(dir + "/reconstructed.ply", *r.reconstructed, {}, {.absolute = absolute}));
  return WriteTextFile(dir + "/result.json", DetectResultJson(r, o, info).Dump());
}

StatusOr<std::vector<std::int32_t>> LabelsPerRecord(const DetectResult& r, std::size_t records, bool instance) {
  const FeaturesResult& f = r.features;
  const std::size_t n = f.cloud.size();
  if (f.from_mesh) return InvalidArgumentError("LabelsPerRecord: the input was a mesh (labels are on its samples)");
  if (n > records || f.input_index.size() != n) return InvalidArgumentError("LabelsPerRecord: the result does not match the input's records");
  std::vector<std::int32_t> out(records, -1);
  const auto& labels = instance ? r.detection.point_instance : r.detection.point_symmetry;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t kept = f.input_index[i];
    const std::uint64_t record = f.source_index.size() == n ? f.source_index[kept] : kept;
    if (record >= records) return InvalidArgumentError("LabelsPerRecord: a point's record index lies past the input's records");
    out[record] = labels[i];
  }
  return out;
}

}  // namespace symscan
