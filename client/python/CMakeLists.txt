# The Python example client's stubs, generated with protoc and Debian's grpc_python_plugin
# (Debian's python3-grpc-tools is too old for proto3 `optional` fields).
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(NOT GRPC_PYTHON_PLUGIN)
  message(STATUS "grpc_python_plugin not found: the Python client's stubs are not generated")
  return()
endif()
set(SYMSCAN_PYTHON_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen CACHE INTERNAL "")
add_custom_command(
  OUTPUT ${SYMSCAN_PYTHON_GEN}/symscan/v1/symscan_pb2.py ${SYMSCAN_PYTHON_GEN}/symscan/v1/symscan_pb2_grpc.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SYMSCAN_PYTHON_GEN}
  COMMAND protobuf::protoc -I ${CMAKE_SOURCE_DIR}/proto --python_out=${SYMSCAN_PYTHON_GEN}
          --grpc_out=${SYMSCAN_PYTHON_GEN} --plugin=protoc-gen-grpc=${GRPC_PYTHON_PLUGIN}
          symscan/v1/symscan.proto
  DEPENDS ${CMAKE_SOURCE_DIR}/proto/symscan/v1/symscan.proto
  COMMENT "Generating the Python stubs of symscan.v1")
add_custom_target(symscan_python_stubs ALL DEPENDS ${SYMSCAN_PYTHON_GEN}/symscan/v1/symscan_pb2_grpc.py)
