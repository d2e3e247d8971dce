# gRPC's CMake config needs protobuf-compiler-grpc installed (its targets file names
# /usr/bin/grpc_cpp_plugin, and configuring fails without it).
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
