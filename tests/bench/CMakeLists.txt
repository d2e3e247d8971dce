# symscan-bench: benchmarks that run a baseline and ours side by side (README "Benchmarks").
include(pcl)
include(liblzf)
add_library(symscan_pcl_baselines STATIC pcl_baselines.cpp)
target_link_libraries(symscan_pcl_baselines PUBLIC symscan_core PRIVATE symscan_pcl)
add_executable(symscan-bench bench_main.cpp flags.cpp features_bench.cpp detect_bench.cpp eval_bench.cpp service_bench.cpp coordination_bench.cpp keypoints_bench.cpp poisson_bench.cpp mirror_bench.cpp
               lzf_bench.cpp tiles_bench.cpp tiles_bench_server.cpp ../support/server_process.cpp)
target_link_libraries(symscan-bench PRIVATE symscan_cli_lib symscan_server_lib symscan_engine symscan_testing symscan_eval symscan_pcl_baselines
                      liblzf::liblzf)
target_compile_definitions(symscan-bench PRIVATE SYMSCAN_SERVER_PATH="$<TARGET_FILE:symscan-server>")
add_dependencies(symscan-bench symscan-server)
