// DetectOptions::Validate: each setting users name is refused just outside its range, accepted
// at both ends, and the message names it as the CLI, the API and result.json do.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "engine/pipeline/detect_pipeline.h"

namespace symscan {
namespace {

struct Bound {
  std::string message;                        // the whole refusal
  std::function<void(DetectOptions&)> set;    // one value just outside the range
};

TEST(DetectOptionsValidateTest, DefaultsAreValid) { EXPECT_TRUE(DetectOptions().Validate().ok()); }

TEST(DetectOptionsValidateTest, EachBoundIsRefusedByName) {
  const std::vector<Bound> bounds = {
      {"max_outer must be in [1, 100000], got 0", [](DetectOptions& o) { o.symmetry.max_outer = 0; }},
      {"max_outer must be in [1, 100000], got 100001", [](DetectOptions& o) { o.symmetry.max_outer = 100001; }},
      {"min_points must be >= 1, got 0", [](DetectOptions& o) { o.symmetry.min_points = 0; }},
      {"max_failed_rounds must be in [1, 1000], got 0", [](DetectOptions& o) { o.symmetry.max_failed_rounds = 0; }},
      {"max_failed_rounds must be in [1, 1000], got 1001", [](DetectOptions& o) { o.symmetry.max_failed_rounds = 1001; }},
      {"inner_trials must be in [1, 100000], got 0", [](DetectOptions& o) { o.symmetry.inner.trials = 0; }},
      {"inner_trials must be in [1, 100000], got 100001", [](DetectOptions& o) { o.symmetry.inner.trials = 100001; }},
      {"candidates must be in [1, 1000], got 0", [](DetectOptions& o) { o.symmetry.candidates.candidates = 0; }},
      {"candidates must be in [1, 1000], got 1001", [](DetectOptions& o) { o.symmetry.candidates.candidates = 1001; }},
      {"lattice_rounds must be in [0, 1000], got -1", [](DetectOptions& o) { o.symmetry.lattice.rounds = -1; }},
      {"lattice_rounds must be in [0, 1000], got 1001", [](DetectOptions& o) { o.symmetry.lattice.rounds = 1001; }},
      {"min_match_score must be a finite value >= 0, got -1", [](DetectOptions& o) { o.symmetry.inner.min_match_score = -1; }},
      {"min_match_score must be a finite value >= 0, got inf",
       [](DetectOptions& o) { o.symmetry.inner.min_match_score = std::numeric_limits<double>::infinity(); }},
      {"min_match_score must be a finite value >= 0, got nan", [](DetectOptions& o) { o.symmetry.inner.min_match_score = std::nan(""); }},
      // Checked by FeaturesOptions::Validate, with the same names.
      {"epsilon_res must be a positive finite length", [](DetectOptions& o) { o.features.epsilon_res = 0.0; }},
      {"threads must be in [0, 1024]", [](DetectOptions& o) { o.features.threads = -1; }},
  };
  for (const Bound& b : bounds) {
    DetectOptions o;
    b.set(o);
    const Status s = o.Validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << b.message;
    EXPECT_EQ(s.message(), b.message);
  }
}

TEST(DetectOptionsValidateTest, BothEndsOfEachRangeAreAccepted) {
  const std::vector<std::function<void(DetectOptions&)>> ends = {
      [](DetectOptions& o) { o.symmetry.max_outer = 1; },
      [](DetectOptions& o) { o.symmetry.max_outer = 100000; },
      [](DetectOptions& o) { o.symmetry.min_points = 1; },
      [](DetectOptions& o) { o.symmetry.max_failed_rounds = 1; },
      [](DetectOptions& o) { o.symmetry.max_failed_rounds = 1000; },
      [](DetectOptions& o) { o.symmetry.inner.trials = 1; },
      [](DetectOptions& o) { o.symmetry.inner.trials = 100000; },
      [](DetectOptions& o) { o.symmetry.candidates.candidates = 1; },
      [](DetectOptions& o) { o.symmetry.candidates.candidates = 1000; },
      [](DetectOptions& o) { o.symmetry.lattice.rounds = 0; },
      [](DetectOptions& o) { o.symmetry.lattice.rounds = 1000; },
      [](DetectOptions& o) { o.symmetry.inner.min_match_score = 0; },
  };
  for (std::size_t i = 0; i < ends.size(); ++i) {
    DetectOptions o;
    ends[i](o);
    EXPECT_TRUE(o.Validate().ok()) << "case " << i << ": " << o.Validate().message();
  }
}

TEST(DetectOptionsValidateTest, NestedOptionStructsAreStillChecked) {
  DetectOptions o;
  o.symmetry.inner.icl_sigma_res = 0;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
  o = DetectOptions();
  o.global_reflections.enabled = true;
  o.features.normal_smoothing = 0;
  EXPECT_NE(o.Validate().message().find("normal_smoothing"), std::string::npos);
}

}  // namespace
}  // namespace symscan
