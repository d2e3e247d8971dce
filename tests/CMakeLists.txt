# tests/ mirrors the source tree: tests/engine/io/ tests engine/io/, and so on.
add_library(symscan_testing STATIC
  support/synthetic_shapes.cpp
  support/glyph_plate.cpp
  support/facade_scene.cpp
  support/reference_poisson_disc.cpp
)
target_link_libraries(symscan_testing PUBLIC symscan_core)
# The evaluation detection is not tuned on: scenes from mesh parts, a scanner simulation and
# geometric precision (tests/eval/).
add_library(symscan_eval STATIC
  eval/labelled_mesh.cpp
  eval/triangle_bvh.cpp
  eval/scanner_simulation.cpp
  eval/scene_families.cpp
  eval/detection_metrics.cpp
  eval/single_objects.cpp
  eval/mesh_copies.cpp
)
target_link_libraries(symscan_eval PUBLIC symscan_core)
# Output files against their JSON Schema (docs/schema/), with Debian's python3-jsonschema.
execute_process(COMMAND /usr/bin/python3 -c "import jsonschema" RESULT_VARIABLE SYMSCAN_JSONSCHEMA_MISSING OUTPUT_QUIET ERROR_QUIET)
if(SYMSCAN_JSONSCHEMA_MISSING)
  message(FATAL_ERROR "the tests validate result.json with /usr/bin/python3 and python3-jsonschema; ./dev.sh installs it")
endif()
add_library(symscan_testing_schema STATIC support/json_schema.cpp)
target_link_libraries(symscan_testing_schema PUBLIC GTest::gtest)
target_compile_definitions(symscan_testing_schema PRIVATE
  SYMSCAN_RESULT_SCHEMA="${CMAKE_SOURCE_DIR}/docs/schema/result.schema.json"
  SYMSCAN_GRAMMAR_SCHEMA="${CMAKE_SOURCE_DIR}/docs/schema/grammar.schema.json"
  SYMSCAN_SCHEMA_VALIDATOR="${CMAKE_CURRENT_SOURCE_DIR}/support/validate_json_schema.py")
# Helpers that run engine stages (features, validation index) for the stage tests.
add_library(symscan_testing_scan STATIC support/scan_features.cpp)
target_link_libraries(symscan_testing_scan PUBLIC symscan_engine symscan_testing)

# symscan_test(name [TIMEOUT seconds] sources...): each discovered test gets the TIMEOUT
# (default 600 s), so a test that hangs fails instead.
function(symscan_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE symscan_engine symscan_testing symscan_testing_scan GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ARG_TIMEOUT})
endfunction()

# Thread and stop tests could hang if broken: a short timeout.
symscan_test(core_test TIMEOUT 60
  engine/core/rigid_transform_test.cpp
  engine/core/status_test.cpp
  engine/core/progress_test.cpp
  engine/core/threading_test.cpp
  engine/core/point_cloud_test.cpp
  engine/core/union_find_test.cpp
)
symscan_test(io_test
  engine/io/ply_reader_test.cpp
  engine/io/pcd_reader_test.cpp
  engine/io/lzf_decompress_test.cpp
  engine/io/las_reader_test.cpp
  engine/io/las_writer_test.cpp
  engine/io/xyz_reader_test.cpp
  engine/io/mesh_readers_test.cpp
  engine/io/malformed_input_test.cpp
  engine/io/fuzz_regression_test.cpp
  engine/io/scan_data_test.cpp
  engine/io/json_test.cpp
  engine/io/mesh_ply_writer_test.cpp
  engine/io/atomic_file_test.cpp
  engine/io/pcd_writer_test.cpp
  engine/io/ply_writer_test.cpp
  engine/io/png_writer_test.cpp
  engine/io/point_sink_test.cpp
  engine/io/read_scan_test.cpp
)
symscan_test(spatial_test
  engine/spatial/kd_tree_test.cpp
  engine/spatial/neighbor_table_test.cpp
  engine/spatial/closest_point_test.cpp
  engine/spatial/morton_order_test.cpp
  engine/spatial/sparse_voxel_grid_test.cpp
)
symscan_test(preprocess_test
  engine/preprocess/estimate_sampling_test.cpp
  engine/preprocess/poisson_disc_subsample_test.cpp
  engine/preprocess/estimate_normals_test.cpp
  engine/preprocess/orient_normals_test.cpp
  engine/preprocess/mean_curvature_test.cpp
  engine/preprocess/sample_mesh_test.cpp
  engine/preprocess/mesh_parts_test.cpp
  engine/preprocess/smooth_normals_test.cpp
  engine/preprocess/local_quadric_test.cpp
  engine/preprocess/mls_projection_test.cpp
)
symscan_test(analysis_test
  engine/analysis/slippage_test.cpp
  engine/analysis/mls_line_features_test.cpp
  engine/analysis/border_line_features_test.cpp
  engine/analysis/mesh_feature_lines_test.cpp
)
symscan_test(keypoints_test
  engine/keypoints/slippage_keypoints_test.cpp
)
symscan_test(matching_test
  engine/matching/feature_graph_test.cpp
  engine/matching/bases_test.cpp
  engine/matching/iterative_closest_lines_test.cpp
  engine/matching/base_matching_test.cpp
)
symscan_test(symmetry_test
  engine/symmetry/ransac_inner_loop_test.cpp
  engine/symmetry/point_labels_test.cpp
  engine/symmetry/segment_copies_test.cpp
  engine/symmetry/concave_split_test.cpp
  engine/symmetry/snap_reflections_test.cpp
  engine/symmetry/geometric_validation_test.cpp
  engine/symmetry/transform_constraint_test.cpp
  engine/symmetry/candidate_loop_test.cpp
  engine/symmetry/lattice_search_test.cpp
  engine/symmetry/mirror_search_test.cpp
  engine/symmetry/refine_symmetry_test.cpp
  engine/symmetry/align_on_scan_test.cpp
  engine/symmetry/close_instance_gaps_test.cpp
  engine/symmetry/complete_instances_test.cpp
  engine/symmetry/global_reflections_test.cpp
  engine/symmetry/detect_symmetries_test.cpp
  engine/symmetry/symmetry_grower_test.cpp
  engine/symmetry/enclosed_flat_fill_test.cpp
  engine/symmetry/feature_evidence_test.cpp
  engine/symmetry/detection_state_test.cpp
  engine/symmetry/outer_loop_stage_test.cpp
  engine/symmetry/lattice_stage_test.cpp
  engine/symmetry/mirror_stage_test.cpp
  engine/symmetry/finish_detection_test.cpp
  engine/symmetry/line_features_test.cpp
)
target_link_libraries(symmetry_test PRIVATE symscan_eval)
symscan_test(reconstruction_test
  engine/reconstruction/symmetry_reconstruction_test.cpp
)
symscan_test(grammar_test
  engine/grammar/mesh_voxel_geometry_test.cpp
  engine/grammar/r_symmetry_test.cpp
  engine/grammar/elementary_docking_sites_test.cpp
  engine/grammar/cut_mesh_by_voxels_test.cpp
  engine/grammar/voxel_set_boundary_curves_test.cpp
  engine/grammar/extract_grammar_test.cpp
  engine/grammar/find_one_grids_test.cpp
  engine/grammar/same_transformation_test.cpp
  engine/grammar/check_r_similarity_test.cpp
  engine/grammar/apply_shape_operation_test.cpp
  engine/grammar/random_variation_test.cpp
  engine/grammar/resize_grid_test.cpp
)
target_link_libraries(grammar_test PRIVATE symscan_eval)
symscan_test(pipeline_test
  engine/pipeline/features_pipeline_test.cpp
  engine/pipeline/line_fragmentation_probe_test.cpp
  engine/pipeline/nothing_found_test.cpp
  engine/pipeline/detect_output_test.cpp
  engine/pipeline/grammar_pipeline_test.cpp
  engine/pipeline/grammar_output_test.cpp
  engine/pipeline/peak_memory_test.cpp
  engine/pipeline/run_job_test.cpp
  engine/pipeline/detect_pipeline_test.cpp
  engine/pipeline/features_output_test.cpp
  engine/pipeline/plan_tiles_test.cpp
  engine/pipeline/merge_tile_detections_test.cpp
  engine/pipeline/run_tiled_job_test.cpp
)
target_link_libraries(pipeline_test PRIVATE symscan_testing_schema symscan_eval)
target_compile_definitions(io_test PRIVATE SYMSCAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# liblzf's compressor writes the LZF streams the decoder tests read back.
include(liblzf)
target_link_libraries(io_test PRIVATE liblzf::liblzf)
# zlib reads WritePng's chunks and pixels back.
find_package(ZLIB REQUIRED)
target_link_libraries(io_test PRIVATE ZLIB::ZLIB)
symscan_test(pipeline_options_test
  engine/pipeline/detect_options_validate_test.cpp
  engine/pipeline/features_option_names_test.cpp
)
symscan_test(visualize_test
  engine/visualize/render_points_test.cpp
)

# The `symscan` CLI's local commands, run as a process.
symscan_test(cli_local_test client/cli/local_commands_test.cpp)
target_link_libraries(cli_local_test PRIVATE symscan_testing_schema symscan_eval)
target_compile_definitions(cli_local_test PRIVATE SYMSCAN_CLI_PATH="$<TARGET_FILE:symscan>")
add_dependencies(cli_local_test symscan)

# The layer rule and the function-length limit over the source tree (tests/architecture/).
add_executable(architecture_test architecture/dependency_rule.cpp architecture/dependency_rule_test.cpp
                                 architecture/function_length.cpp architecture/function_length_test.cpp)
target_link_libraries(architecture_test PRIVATE GTest::gtest_main)
target_compile_definitions(architecture_test PRIVATE SYMSCAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(architecture_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

if(SYMSCAN_BUILD_BENCH)
  add_subdirectory(bench)
endif()

symscan_test(eval_test
  eval/labelled_mesh_test.cpp
  eval/triangle_bvh_test.cpp
  eval/scanner_simulation_test.cpp
  eval/scene_families_test.cpp
  eval/detection_metrics_test.cpp
  eval/mesh_copies_test.cpp
)
target_link_libraries(eval_test PRIVATE symscan_eval)

symscan_test(integration_test integration/real_data_test.cpp)
symscan_test(support_test support/facade_scene_test.cpp)

add_executable(proto_test proto/symscan_proto_test.cpp)
target_link_libraries(proto_test PRIVATE symscan_proto GTest::gtest_main)
gtest_discover_tests(proto_test DISCOVERY_TIMEOUT 60)

# Service: unit tests of server/ parts, then the real server process over loopback.
add_subdirectory(proto)

add_executable(server_test
  server/store/job_store_test.cpp
  server/store/sqlite_job_store_test.cpp
  server/store/postgres_job_store_test.cpp
  server/objects/s3_object_store_test.cpp
  support/test_postgres.cpp
  server/config/server_config_test.cpp
  server/convert/parameters_test.cpp
  server/uploads/sha256_test.cpp
  server/uploads/upload_files_test.cpp
  server/logging/log_context_test.cpp
  server/logging/log_value_test.cpp
  server/jobs/ids_test.cpp
  server/jobs/server_path_test.cpp
  server/jobs/request_checks_test.cpp
  server/jobs/job_runner_test.cpp
  server/jobs/job_events_test.cpp
  server/convert/status_test.cpp
  server/service/thread_pool_test.cpp
  server/service/result_plan_test.cpp
  server/convert/job_result_test.cpp
  server/app/server_app_test.cpp
)
target_link_libraries(server_test PRIVATE symscan_server_lib symscan_testing symscan_testing_schema GTest::gtest_main)
gtest_discover_tests(server_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Replicas: several symscan-server processes on one PostgreSQL store and one data directory.
add_executable(replicas_test integration/replicas_test.cpp support/server_process.cpp support/test_postgres.cpp)
target_link_libraries(replicas_test PRIVATE symscan_sdk symscan_server_lib symscan_engine symscan_testing PkgConfig::LIBPQ GTest::gtest_main)
target_compile_definitions(replicas_test PRIVATE SYMSCAN_SERVER_PATH="$<TARGET_FILE:symscan-server>")
add_dependencies(replicas_test symscan-server)
gtest_discover_tests(replicas_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
add_executable(tiled_jobs_test integration/tiled_jobs_test.cpp support/server_process.cpp support/test_postgres.cpp)
target_link_libraries(tiled_jobs_test PRIVATE symscan_sdk symscan_engine symscan_testing PkgConfig::LIBPQ GTest::gtest_main)
target_compile_definitions(tiled_jobs_test PRIVATE SYMSCAN_SERVER_PATH="$<TARGET_FILE:symscan-server>")
add_dependencies(tiled_jobs_test symscan-server)
gtest_discover_tests(tiled_jobs_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
add_executable(replicas_fault_test integration/replicas_fault_test.cpp support/server_process.cpp support/test_postgres.cpp)
target_link_libraries(replicas_fault_test PRIVATE symscan_sdk symscan_engine symscan_testing PkgConfig::LIBPQ GTest::gtest_main)
target_compile_definitions(replicas_fault_test PRIVATE SYMSCAN_SERVER_PATH="$<TARGET_FILE:symscan-server>"
                                                   SYMSCAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(replicas_fault_test symscan-server)
gtest_discover_tests(replicas_fault_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

add_executable(service_test integration/service_test.cpp support/server_process.cpp support/test_certificates.cpp)
target_link_libraries(service_test PRIVATE symscan_sdk symscan_engine symscan_testing symscan_testing_schema symscan_test_protos
                                           GTest::gtest_main)
target_compile_definitions(service_test PRIVATE SYMSCAN_SERVER_PATH="$<TARGET_FILE:symscan-server>")
add_dependencies(service_test symscan-server)
gtest_discover_tests(service_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

add_executable(cli_remote_test client/cli/remote_commands_test.cpp support/server_process.cpp)
target_link_libraries(cli_remote_test PRIVATE symscan_engine symscan_testing symscan_testing_schema GTest::gtest_main)
target_compile_definitions(cli_remote_test PRIVATE SYMSCAN_SERVER_PATH="$<TARGET_FILE:symscan-server>"
                                                   SYMSCAN_CLI_PATH="$<TARGET_FILE:symscan>")
add_dependencies(cli_remote_test symscan-server symscan)
gtest_discover_tests(cli_remote_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The SDK against a real symscan-server process over loopback.
add_executable(sdk_test client/sdk/symscan_client_test.cpp support/server_process.cpp)
target_link_libraries(sdk_test PRIVATE symscan_sdk symscan_engine symscan_testing GTest::gtest_main)
target_compile_definitions(sdk_test PRIVATE SYMSCAN_SERVER_PATH="$<TARGET_FILE:symscan-server>")
add_dependencies(sdk_test symscan-server)
gtest_discover_tests(sdk_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Parts of the symscan CLI in-process.
add_executable(cli_test client/cli/progress_printer_test.cpp)
target_link_libraries(cli_test PRIVATE symscan_cli_lib GTest::gtest_main)
gtest_discover_tests(cli_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

# The CLI's engine options refuse a value as the server does (the symscan binary and ToJobSpec).
add_executable(cli_engine_options_test client/cli/engine_options_test.cpp)
target_link_libraries(cli_engine_options_test PRIVATE symscan_server_lib GTest::gtest_main)
target_compile_definitions(cli_engine_options_test PRIVATE SYMSCAN_CLI_PATH="$<TARGET_FILE:symscan>")
add_dependencies(cli_engine_options_test symscan)
gtest_discover_tests(cli_engine_options_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The Python example client, on Debian's interpreter (it sees python3-grpcio).
if(TARGET symscan_python_stubs AND EXISTS /usr/bin/python3)
  add_executable(symscan_write_glyph_plate support/write_glyph_plate_main.cpp)
  target_link_libraries(symscan_write_glyph_plate PRIVATE symscan_engine symscan_testing)
  add_test(NAME python_client_test
           COMMAND ${CMAKE_COMMAND} -E env PYTHONDONTWRITEBYTECODE=1 /bin/sh -c
                   "$<TARGET_FILE:symscan_write_glyph_plate> python_plate.ply && /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/client/python/symscan_client_test.py $<TARGET_FILE:symscan-server> ${SYMSCAN_PYTHON_GEN} python_plate.ply ${CMAKE_SOURCE_DIR}")
  set_tests_properties(python_client_test PROPERTIES TIMEOUT 600)
endif()
