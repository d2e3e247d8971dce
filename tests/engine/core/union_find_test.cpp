#include "engine/core/union_find.h"

#include <gtest/gtest.h>

namespace symscan {
namespace {

TEST(UnionFindTest, JoinsSetsAndTheSmallestMemberIsTheRoot) {
  UnionFind sets(6);
  EXPECT_EQ(sets.size(), 6u);
  for (std::uint32_t i = 0; i < 6; ++i) EXPECT_EQ(sets.Find(i), i);
  sets.Join(4, 2);
  sets.Join(5, 4);
  sets.Join(3, 1);
  EXPECT_EQ(sets.Find(5), 2u);
  EXPECT_EQ(sets.Find(4), 2u);
  EXPECT_EQ(sets.Find(3), 1u);
  EXPECT_EQ(sets.Find(0), 0u);
  sets.Join(1, 5);  // joins {1, 3} and {2, 4, 5}
  for (std::uint32_t i : {2u, 3u, 4u, 5u}) EXPECT_EQ(sets.Find(i), 1u);
  sets.Join(3, 3);
  EXPECT_EQ(sets.Find(3), 1u);
}

TEST(UnionFindTest, RootsDoNotDependOnTheJoinOrder) {
  UnionFind a(4), b(4);
  a.Join(0, 1), a.Join(2, 3), a.Join(1, 3);
  b.Join(3, 1), b.Join(2, 0), b.Join(1, 0);
  for (std::uint32_t i = 0; i < 4; ++i) EXPECT_EQ(a.Find(i), b.Find(i));
}

}  // namespace
}  // namespace symscan
