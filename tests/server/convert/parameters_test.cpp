// Proto Parameters -> JobSpec: defaults, caps, and a bad field named as the client wrote it.
#include "server/convert/parameters.h"

#include <gtest/gtest.h>

#include <cmath>

namespace symscan::server {
namespace {

TEST(ParametersTest, UnsetFieldsKeepEngineDefaults) {
  auto spec = ToJobSpec(v1::JOB_KIND_DETECT, v1::Parameters(), 2, 1000);
  ASSERT_TRUE(spec.ok()) << spec.status().ToString();
  const DetectOptions defaults;
  EXPECT_EQ(spec->kind, JobKind::kDetect);
  EXPECT_FALSE(spec->detect.features.epsilon_res.has_value());
  EXPECT_EQ(spec->detect.symmetry.max_outer, defaults.symmetry.max_outer);
  EXPECT_EQ(spec->detect.features.threads, 2);  // the server's per-job cap
  EXPECT_EQ(spec->read.max_points, 1000u);
}

TEST(ParametersTest, FieldsReachTheEngineOptions) {
  v1::Parameters p;
  p.set_epsilon_res(0.02);
  p.set_seed(9);
  p.set_threads(8);
  p.set_max_outer(3);
  p.set_lattice_rounds(0);
  p.set_normals("estimate");
  p.set_non_finite(v1::NON_FINITE_POLICY_REJECT);
  p.set_reconstruct(true);
  auto spec = ToJobSpec(v1::JOB_KIND_FEATURES, p, 2, 1000);
  ASSERT_TRUE(spec.ok());
  EXPECT_EQ(spec->kind, JobKind::kFeatures);
  EXPECT_DOUBLE_EQ(*spec->detect.features.epsilon_res, 0.02);
  EXPECT_EQ(spec->detect.features.seed, 9u);
  EXPECT_EQ(spec->detect.features.threads, 2);  // capped
  EXPECT_EQ(spec->detect.symmetry.max_outer, 3);
  EXPECT_EQ(spec->detect.symmetry.lattice.rounds, 0);  // 0 is a value (off), not "unset"
  EXPECT_EQ(spec->detect.features.normals, NormalsMode::kEstimate);
  EXPECT_EQ(spec->read.non_finite, NonFinitePolicy::kReject);
  EXPECT_TRUE(spec->detect.reconstruct);
}

TEST(ParametersTest, BadFieldsAreRefusedByName) {
  struct Case {
    const char* field;
    std::function<void(v1::Parameters&)> set;
  };
  const std::vector<Case> cases = {
      {"parameters.epsilon_res", [](v1::Parameters& p) { p.set_epsilon_res(-1); }},
      {"parameters.epsilon_res", [](v1::Parameters& p) { p.set_epsilon_res(std::nan("")); }},
      {"parameters.threads", [](v1::Parameters& p) { p.set_threads(-2); }},
      {"parameters.max_outer", [](v1::Parameters& p) { p.set_max_outer(0); }},
      {"parameters.lattice_rounds", [](v1::Parameters& p) { p.set_lattice_rounds(-1); }},
      {"parameters.inner_trials", [](v1::Parameters& p) { p.set_inner_trials(0); }},
      {"parameters.candidates", [](v1::Parameters& p) { p.set_candidates(5000); }},
      {"parameters.min_match_score", [](v1::Parameters& p) { p.set_min_match_score(-3); }},
      {"parameters.max_points", [](v1::Parameters& p) { p.set_max_points(5000); }},
      {"parameters.normals", [](v1::Parameters& p) { p.set_normals("guess"); }},
      {"parameters.spacing_statistic", [](v1::Parameters& p) { p.set_spacing_statistic("mean"); }},
      {"parameters.mesh_lines", [](v1::Parameters& p) { p.set_mesh_lines("x"); }},
  };
  for (const Case& c : cases) {
    v1::Parameters p;
    c.set(p);
    auto spec = ToJobSpec(v1::JOB_KIND_DETECT, p, 2, 1000);
    ASSERT_FALSE(spec.ok()) << c.field;
    EXPECT_EQ(spec.status().code(), StatusCode::kInvalidArgument) << c.field;
    EXPECT_NE(spec.status().message().find(c.field), std::string::npos) << spec.status().message();
  }
  EXPECT_FALSE(ToJobSpec(static_cast<v1::JobKind>(77), v1::Parameters(), 2, 1000).ok());
}

TEST(ParametersTest, TilingFieldsReachTheSpecAndATileRoundTrips) {
  v1::Parameters p;
  p.set_tile_size(25);
  p.set_tile_overlap(2);
  auto spec = ToJobSpec(v1::JOB_KIND_DETECT, p, 2, 1000);
  ASSERT_TRUE(spec.ok()) << spec.status().ToString();
  EXPECT_EQ(spec->tiling.size, 25);
  EXPECT_EQ(spec->tiling.overlap, 2.0);
  EXPECT_FALSE(spec->tile.has_value());
  // A features job cannot be tiled; a negative size is refused by name.
  EXPECT_EQ(ToJobSpec(v1::JOB_KIND_FEATURES, p, 2, 1000).status().code(), StatusCode::kInvalidArgument);
  p.set_tile_size(-1);
  auto bad = ToJobSpec(v1::JOB_KIND_DETECT, p, 2, 1000);
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("tile_size"), std::string::npos) << bad.status().message();

  Tile t;
  t.index = 4;
  t.cell = {1, 2, 0};
  t.core_min = {0, 10, -1};
  t.core_max = {10, 20, 5};
  t.min = {-1, 9, -1};
  t.max = {11, 21, 5};
  t.last_z = true;
  auto back = FromProtoTile(ToProtoTile(t));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->index, 4);
  EXPECT_EQ(back->cell, t.cell);
  EXPECT_EQ(back->min, t.min);
  EXPECT_EQ(back->core_max, t.core_max);
  EXPECT_TRUE(back->last_z);
  EXPECT_FALSE(back->last_x);
  v1::Tile broken = ToProtoTile(t);
  broken.clear_min();
  EXPECT_EQ(FromProtoTile(broken).status().code(), StatusCode::kInvalidArgument);
  broken = ToProtoTile(t);
  broken.set_max(0, -5);  // max below the core
  EXPECT_EQ(FromProtoTile(broken).status().code(), StatusCode::kInvalidArgument);
  broken = ToProtoTile(t);
  broken.set_core_min(1, std::nan(""));
  EXPECT_EQ(FromProtoTile(broken).status().code(), StatusCode::kInvalidArgument);
  v1::Parameters with_tile;
  *with_tile.mutable_tile() = broken;
  auto refused = ToJobSpec(v1::JOB_KIND_DETECT, with_tile, 2, 1000);
  EXPECT_NE(refused.status().message().find("parameters.tile"), std::string::npos) << refused.status().message();
}

}  // namespace
}  // namespace symscan::server
