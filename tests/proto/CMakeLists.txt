# Test-only protos (the reflection client of service_test), built like proto/.
add_library(symscan_test_protos STATIC grpc/reflection/v1alpha/reflection.proto)
target_link_libraries(symscan_test_protos PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(symscan_test_protos PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET symscan_test_protos LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
protobuf_generate(TARGET symscan_test_protos LANGUAGE grpc GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(symscan_test_protos PRIVATE -w)
