// The v1 API contract: the service's methods and the messages' key fields exist and
// round-trip (a renamed field or method fails here before any client breaks).
#include <gtest/gtest.h>

#include "symscan/v1/symscan.grpc.pb.h"
#include "symscan/v1/symscan.pb.h"

namespace symscan {
namespace {

TEST(SymscanProtoTest, ServiceHasEveryMethod) {
  EXPECT_STREQ(v1::Symscan::service_full_name(), "symscan.v1.Symscan");
  const auto* file = v1::Job::descriptor()->file();
  const auto* svc = file->FindServiceByName("Symscan");
  ASSERT_NE(svc, nullptr);
  for (const char* m : {"UploadScan", "QueryUpload", "SubmitJob", "GetJob", "ListJobs", "CancelJob", "DeleteJob", "WatchJob",
                        "StreamResults"})
    EXPECT_NE(svc->FindMethodByName(m), nullptr) << m;
  EXPECT_TRUE(svc->FindMethodByName("UploadScan")->client_streaming());
  EXPECT_TRUE(svc->FindMethodByName("WatchJob")->server_streaming());
  EXPECT_TRUE(svc->FindMethodByName("StreamResults")->server_streaming());
  EXPECT_FALSE(svc->FindMethodByName("SubmitJob")->server_streaming());
}

TEST(SymscanProtoTest, SubmitJobRoundTripsWithOptionalParameters) {
  v1::SubmitJobRequest req;
  req.set_upload_id("u-1");
  req.set_kind(v1::JOB_KIND_DETECT);
  req.set_idempotency_key("k");
  req.set_priority(3);
  req.mutable_parameters()->set_epsilon_res(0.01);
  req.mutable_parameters()->set_seed(7);
  const std::string wire = req.SerializeAsString();
  v1::SubmitJobRequest back;
  ASSERT_TRUE(back.ParseFromString(wire));
  EXPECT_EQ(back.upload_id(), "u-1");
  EXPECT_EQ(back.input_case(), v1::SubmitJobRequest::kUploadId);
  EXPECT_TRUE(back.parameters().has_epsilon_res());
  EXPECT_FALSE(back.parameters().has_max_outer());  // unset = engine default
  EXPECT_DOUBLE_EQ(back.parameters().epsilon_res(), 0.01);
  EXPECT_EQ(back.parameters().seed(), 7u);
}

}  // namespace
}  // namespace symscan
