// ReadOptions::Validate: each bound is refused by name; the defaults are valid.
#include "engine/io/scan_data.h"

#include <gtest/gtest.h>

#include <limits>

namespace symscan {
namespace {

TEST(ReadOptionsValidateTest, DefaultsAreValid) { EXPECT_TRUE(ReadOptions().Validate().ok()); }

TEST(ReadOptionsValidateTest, EachBoundIsRefusedByName) {
  ReadOptions o;
  o.max_points = 0;
  EXPECT_EQ(o.Validate().message(), "max_points must be >= 1, got 0");
  o = ReadOptions();
  o.max_faces = 0;
  EXPECT_EQ(o.Validate().message(), "max_faces must be >= 1, got 0");
  o = ReadOptions();
  o.origin = Eigen::Vector3d(0, std::numeric_limits<double>::quiet_NaN(), 0);
  EXPECT_EQ(o.Validate().message(), "origin must be finite");
  o = ReadOptions();
  o.auto_origin_threshold = 0;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(o.Validate().message().find("auto_origin_threshold"), std::string::npos);
  o.auto_origin_threshold = std::numeric_limits<double>::infinity();
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
}

TEST(ReadOptionsValidateTest, SmallestLimitsAreAccepted) {
  ReadOptions o;
  o.max_points = 1;
  o.max_faces = 1;
  o.origin = Eigen::Vector3d(500000.0, 5000000.0, 10.0);
  EXPECT_TRUE(o.Validate().ok());
}

}  // namespace
}  // namespace symscan
