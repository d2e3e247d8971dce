// The one place engine Status and gRPC status meet; the codes map one-to-one.
#pragma once

#include <grpcpp/support/status.h>

#include "engine/core/status.h"

namespace symscan::server {

// Same code, same message. OK maps to OK; nothing maps to UNKNOWN.
grpc::Status ToGrpcStatus(const Status& status);
// For JobError.code (google.rpc.Code numbers equal StatusCode numbers).
int ToRpcCode(StatusCode code);

}  // namespace symscan::server
