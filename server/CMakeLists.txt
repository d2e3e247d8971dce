# server/: symscan-server. Depends on engine/ and proto/; the proto <-> engine conversion
# lives in convert/ only.
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)

add_library(symscan_server_lib STATIC
  config/server_config.cpp
  convert/status.cpp
  convert/parameters.cpp
  convert/job_result.cpp
  store/sqlite_job_store.cpp
  uploads/upload_files.cpp
  util/sha256.cpp
  util/paths.cpp
  util/ids.cpp
  util/log_context.cpp
  util/thread_pool.cpp
  jobs/job_events.cpp
  jobs/job_runner.cpp
  service/result_plan.cpp
  service/symscan_service.cpp
  app/server_app.cpp
)
target_link_libraries(symscan_server_lib PUBLIC symscan_engine symscan_proto gRPC::grpc++ gRPC::grpc++_reflection
                      SQLite::SQLite3 OpenSSL::Crypto)

add_executable(symscan-server main.cpp)
target_link_libraries(symscan-server PRIVATE symscan_server_lib)
