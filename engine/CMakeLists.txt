# engine/: geometry algorithms. Never links gRPC or protobuf (checked by a test).

add_library(symscan_core STATIC
  core/status.cpp
  core/point_cloud.cpp
  core/rigid_transform.cpp
  core/progress.cpp
  core/threading.cpp
)
target_link_libraries(symscan_core PUBLIC Eigen3::Eigen TBB::tbb OpenMP::OpenMP_CXX)

add_library(symscan_io STATIC
  io/point_sink.cpp
  io/ply_reader.cpp
  io/pcd_reader.cpp
  io/lzf_decompress.cpp
  io/xyz_reader.cpp
  io/las_reader.cpp
  io/las_writer.cpp
  io/mesh_readers.cpp
  io/read_scan.cpp
  io/scan_data.cpp
  io/ply_writer.cpp
  io/mesh_ply_writer.cpp
  io/pcd_writer.cpp
  io/atomic_file.cpp
  io/json.cpp
  io/png_writer.cpp
)
find_package(ZLIB REQUIRED)
target_link_libraries(symscan_io PUBLIC symscan_core nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)

add_library(symscan_engine STATIC
  spatial/kd_tree.cpp
  spatial/morton_order.cpp
  spatial/neighbor_table.cpp
  spatial/sparse_voxel_grid.cpp
  preprocess/estimate_sampling.cpp
  preprocess/poisson_disc_subsample.cpp
  preprocess/sample_mesh.cpp
  preprocess/mesh_parts.cpp
  preprocess/estimate_normals.cpp
  preprocess/orient_normals.cpp
  preprocess/local_quadric.cpp
  preprocess/mls_projection.cpp
  preprocess/mean_curvature.cpp
  preprocess/smooth_normals.cpp
  analysis/slippage.cpp
  keypoints/slippage_keypoints.cpp
  analysis/border_line_features.cpp
  analysis/mls_line_features.cpp
  analysis/mesh_feature_lines.cpp
  matching/feature_graph.cpp
  matching/bases.cpp
  matching/base_matching.cpp
  matching/iterative_closest_lines.cpp
  symmetry/line_features.cpp
  symmetry/ransac_inner_loop.cpp
  symmetry/point_labels.cpp
  symmetry/geometric_validation.cpp
  symmetry/symmetry_grower.cpp
  symmetry/enclosed_flat_fill.cpp
  symmetry/feature_evidence.cpp
  symmetry/transform_constraint.cpp
  symmetry/candidate_loop.cpp
  symmetry/refine_symmetry.cpp
  symmetry/align_on_scan.cpp
  symmetry/close_instance_gaps.cpp
  symmetry/complete_instances.cpp
  symmetry/lattice_search.cpp
  symmetry/mirror_search.cpp
  symmetry/global_reflections.cpp
  symmetry/support_planes.cpp
  symmetry/segment_copies.cpp
  symmetry/concave_split.cpp
  symmetry/segment_stage.cpp
  symmetry/verify_instances.cpp
  symmetry/snap_reflections.cpp
  symmetry/detection_state.cpp
  symmetry/outer_loop_stage.cpp
  symmetry/lattice_stage.cpp
  symmetry/mirror_stage.cpp
  symmetry/finish_detection.cpp
  symmetry/detect_symmetries.cpp
  reconstruction/symmetry_reconstruction.cpp
  grammar/mesh_voxel_geometry.cpp
  grammar/r_symmetry.cpp
  grammar/elementary_docking_sites.cpp
  grammar/cut_mesh_by_voxels.cpp
  grammar/voxel_set_boundary_curves.cpp
  grammar/find_one_grids.cpp
  grammar/extract_grammar.cpp
  grammar/check_r_similarity.cpp
  grammar/apply_shape_operation.cpp
  grammar/random_variation.cpp
  grammar/resize_grid.cpp
  pipeline/features_pipeline.cpp
  pipeline/features_option_names.cpp
  pipeline/line_fragmentation_probe.cpp
  pipeline/detect_pipeline.cpp
  pipeline/detect_options_validate.cpp
  pipeline/detect_output.cpp
  pipeline/nothing_found.cpp
  pipeline/features_output.cpp
  pipeline/peak_memory.cpp
  pipeline/run_job.cpp
  pipeline/plan_tiles.cpp
  pipeline/merge_tile_detections.cpp
  pipeline/read_tile_detection.cpp
  pipeline/run_tiled_job.cpp
  pipeline/grammar_pipeline.cpp
  pipeline/grammar_output.cpp
  visualize/render_points.cpp
)
target_link_libraries(symscan_engine PUBLIC symscan_io symscan_core spdlog::spdlog PRIVATE symscan_nanoflann OpenVDB::openvdb)
