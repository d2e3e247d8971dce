#include "server/convert/status.h"

namespace symscan::server {

int ToRpcCode(StatusCode code) { return static_cast<int>(code); }

grpc::Status ToGrpcStatus(const Status& status) {
  if (status.ok()) return grpc::Status::OK;
  grpc::StatusCode c = grpc::StatusCode::INTERNAL;
  switch (status.code()) {
    case StatusCode::kOk: c = grpc::StatusCode::OK; break;
    case StatusCode::kCancelled: c = grpc::StatusCode::CANCELLED; break;
    case StatusCode::kInvalidArgument: c = grpc::StatusCode::INVALID_ARGUMENT; break;
    case StatusCode::kNotFound: c = grpc::StatusCode::NOT_FOUND; break;
    case StatusCode::kResourceExhausted: c = grpc::StatusCode::RESOURCE_EXHAUSTED; break;
    case StatusCode::kFailedPrecondition: c = grpc::StatusCode::FAILED_PRECONDITION; break;
    case StatusCode::kAborted: c = grpc::StatusCode::ABORTED; break;
    case StatusCode::kUnimplemented: c = grpc::StatusCode::UNIMPLEMENTED; break;
    case StatusCode::kInternal: c = grpc::StatusCode::INTERNAL; break;
    case StatusCode::kUnavailable: c = grpc::StatusCode::UNAVAILABLE; break;
    case StatusCode::kDataLoss: c = grpc::StatusCode::DATA_LOSS; break;
  }
  return {c, status.message()};
}

}  // namespace symscan::server
