# proto/: one library with the generated messages and gRPC stubs (route_guide pattern:
# protobuf_generate once for C++ and once with the gRPC plugin).
add_library(symscan_proto STATIC symscan/v1/symscan.proto symscan/v1/stored_result.proto
            grpc/health/v1/health.proto)
target_link_libraries(symscan_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(symscan_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET symscan_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
protobuf_generate(TARGET symscan_proto LANGUAGE grpc GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
# Generated code is not ours to fix.
target_compile_options(symscan_proto PRIVATE -w)
