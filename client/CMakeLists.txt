# client/: the C++ SDK (proto/ only, never the engine) and the symscan CLI, whose local
# commands also link the engine.
find_package(OpenSSL REQUIRED)
find_package(absl CONFIG REQUIRED)

add_library(symscan_sdk STATIC sdk/symscan_client.cpp)
target_link_libraries(symscan_sdk PUBLIC symscan_proto gRPC::grpc++ absl::status absl::statusor PRIVATE OpenSSL::Crypto)

add_library(symscan_cli_lib STATIC
  cli/engine_options.cpp
  cli/progress_printer.cpp
  cli/local_commands.cpp
  cli/remote_commands.cpp
)
target_link_libraries(symscan_cli_lib PUBLIC symscan_engine symscan_sdk PRIVATE CLI11::CLI11)

add_executable(symscan cli/main.cpp)
target_link_libraries(symscan PRIVATE symscan_cli_lib CLI11::CLI11)
add_subdirectory(python)
