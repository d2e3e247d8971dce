// The one mapping between engine Status and gRPC status: every code to the gRPC code of the
// same name and number, the message kept, nothing to UNKNOWN.
#include "server/convert/status.h"

#include <gtest/gtest.h>

namespace symscan::server {
namespace {

TEST(StatusConvertTest, EveryCodeMapsToTheSameNamedGrpcCode) {
  const std::pair<Status, grpc::StatusCode> cases[] = {
      {CancelledError("c"), grpc::StatusCode::CANCELLED},
      {InvalidArgumentError("i"), grpc::StatusCode::INVALID_ARGUMENT},
      {NotFoundError("n"), grpc::StatusCode::NOT_FOUND},
      {ResourceExhaustedError("r"), grpc::StatusCode::RESOURCE_EXHAUSTED},
      {FailedPreconditionError("f"), grpc::StatusCode::FAILED_PRECONDITION},
      {AbortedError("a"), grpc::StatusCode::ABORTED},
      {UnimplementedError("u"), grpc::StatusCode::UNIMPLEMENTED},
      {InternalError("x"), grpc::StatusCode::INTERNAL},
      {DataLossError("d"), grpc::StatusCode::DATA_LOSS},
  };
  for (const auto& [status, code] : cases) {
    const grpc::Status g = ToGrpcStatus(status);
    EXPECT_EQ(g.error_code(), code) << status.ToString();
    EXPECT_NE(g.error_code(), grpc::StatusCode::UNKNOWN);
    EXPECT_EQ(g.error_message(), status.message());
    EXPECT_EQ(ToRpcCode(status.code()), static_cast<int>(code)) << status.ToString();
  }
  EXPECT_TRUE(ToGrpcStatus(Status::Ok()).ok());
  EXPECT_EQ(ToRpcCode(StatusCode::kOk), 0);
}

}  // namespace
}  // namespace symscan::server
