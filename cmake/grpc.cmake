# gRPC's CMake config needs protobuf-compiler-grpc installed (its targets file names
# /usr/bin/grpc_cpp_plugin; PITFALLS.md).
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
