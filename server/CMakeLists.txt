# server/: symscan-server. Depends on engine/ and proto/; the proto <-> engine conversion
# lives in convert/ only.
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(CURL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET GLOBAL libpq)

add_library(symscan_server_lib STATIC
  config/server_config.cpp
  convert/status.cpp
  convert/parameters.cpp
  convert/job_result.cpp
  store/job_transitions.cpp
  store/sqlite_job_store.cpp
  store/postgres_job_store.cpp
  objects/s3_object_store.cpp
  uploads/sha256.cpp
  uploads/upload_files.cpp
  logging/log_context.cpp
  logging/log_value.cpp
  jobs/ids.cpp
  jobs/request_checks.cpp
  jobs/server_path.cpp
  jobs/job_events.cpp
  jobs/job_runner.cpp
  jobs/tiled_job.cpp
  jobs/store_watcher.cpp
  service/thread_pool.cpp
  service/result_plan.cpp
  service/symscan_service.cpp
  app/server_app.cpp
)
target_link_libraries(symscan_server_lib PUBLIC symscan_engine symscan_proto gRPC::grpc++ gRPC::grpc++_reflection
                      SQLite::SQLite3 PkgConfig::LIBPQ CURL::libcurl OpenSSL::Crypto)

add_executable(symscan-server main.cpp)
target_link_libraries(symscan-server PRIVATE symscan_server_lib)
