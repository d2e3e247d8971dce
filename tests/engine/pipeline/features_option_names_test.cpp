// The names of FeaturesOptions' modes: every mode reads back from its name, and a bad name is
// refused listing the accepted ones.
#include "engine/pipeline/features_option_names.h"

#include <gtest/gtest.h>

namespace symscan {
namespace {

TEST(FeaturesOptionNamesTest, EveryModeReadsBackFromItsName) {
  for (NormalsMode m : {NormalsMode::kAuto, NormalsMode::kEstimate}) EXPECT_EQ(*ParseNormalsMode(NormalsModeName(m)), m);
  for (MeshLinesMode m : {MeshLinesMode::kExact, MeshLinesMode::kMls}) EXPECT_EQ(*ParseMeshLinesMode(MeshLinesModeName(m)), m);
  for (SpacingStatistic s : {SpacingStatistic::kAuto, SpacingStatistic::kMedian, SpacingStatistic::kAreaWeightedMedian,
                             SpacingStatistic::kDensity})
    EXPECT_EQ(*ParseSpacingStatistic(SpacingStatisticName(s)), s);
  EXPECT_STREQ(NormalsModeName(FeaturesOptions().normals), "auto");
  EXPECT_STREQ(MeshLinesModeName(FeaturesOptions().mesh_lines), "exact");
  EXPECT_STREQ(SpacingStatisticName(FeaturesOptions().spacing_statistic), "auto");
}

TEST(FeaturesOptionNamesTest, BadNamesListTheAcceptedOnes) {
  EXPECT_EQ(ParseNormalsMode("guess").status().message(), "must be 'auto' or 'estimate', got 'guess'");
  EXPECT_EQ(ParseMeshLinesMode("x").status().message(), "must be 'exact' or 'mls', got 'x'");
  EXPECT_EQ(ParseSpacingStatistic("mean").status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace symscan
