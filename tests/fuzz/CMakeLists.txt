# libFuzzer targets, one per parser (configure with -DSYMSCAN_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++).
# Only engine/core and engine/io are compiled: the parsers have no other dependencies.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SYMSCAN_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
set(FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
add_library(symscan_io_fuzzlib STATIC
  ${CMAKE_SOURCE_DIR}/engine/core/status.cpp
  ${CMAKE_SOURCE_DIR}/engine/core/point_cloud.cpp
  ${CMAKE_SOURCE_DIR}/engine/io/point_sink.cpp
  ${CMAKE_SOURCE_DIR}/engine/io/ply_reader.cpp
  ${CMAKE_SOURCE_DIR}/engine/io/pcd_reader.cpp
  ${CMAKE_SOURCE_DIR}/engine/io/lzf_decompress.cpp
  ${CMAKE_SOURCE_DIR}/engine/io/xyz_reader.cpp
  ${CMAKE_SOURCE_DIR}/engine/io/las_reader.cpp
  ${CMAKE_SOURCE_DIR}/engine/io/mesh_readers.cpp
)
target_compile_options(symscan_io_fuzzlib PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
target_link_libraries(symscan_io_fuzzlib PUBLIC Eigen3::Eigen)
foreach(reader ply pcd las xyz obj off stl)
  add_executable(fuzz_${reader} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${reader} PRIVATE SYMSCAN_FUZZ_READER=${reader})
  target_compile_options(fuzz_${reader} PRIVATE ${FUZZ_FLAGS})
  target_link_options(fuzz_${reader} PRIVATE ${FUZZ_FLAGS})
  target_link_libraries(fuzz_${reader} PRIVATE symscan_io_fuzzlib)
endforeach()

# symscan-server's config parsers (flags and config files).
add_executable(fuzz_config fuzz_server_config.cpp ${CMAKE_SOURCE_DIR}/server/config/server_config.cpp
               ${CMAKE_SOURCE_DIR}/engine/core/status.cpp)
target_compile_options(fuzz_config PRIVATE ${FUZZ_FLAGS})
target_link_options(fuzz_config PRIVATE ${FUZZ_FLAGS})

# What a request names: ids, names, paths under the data root, and their log escaping.
add_executable(fuzz_request fuzz_request.cpp ${CMAKE_SOURCE_DIR}/server/jobs/request_checks.cpp
               ${CMAKE_SOURCE_DIR}/server/logging/log_value.cpp ${CMAKE_SOURCE_DIR}/server/jobs/server_path.cpp
               ${CMAKE_SOURCE_DIR}/engine/io/read_scan.cpp)
target_include_directories(fuzz_request PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_options(fuzz_request PRIVATE ${FUZZ_FLAGS})
target_link_options(fuzz_request PRIVATE ${FUZZ_FLAGS})
target_link_libraries(fuzz_request PRIVATE symscan_io_fuzzlib)
