# client/: the symscan CLI (and, with the service issue, the gRPC SDK).
add_library(symscan_cli_lib STATIC
  cli/flags.cpp
  cli/progress_printer.cpp
  cli/local_commands.cpp
)
target_link_libraries(symscan_cli_lib PUBLIC symscan_engine)

add_executable(symscan cli/main.cpp)
target_link_libraries(symscan PRIVATE symscan_cli_lib)
