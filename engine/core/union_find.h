// UnionFind: disjoint sets over 0..n-1 with path halving; Join makes the smaller root the
// representative, so Find gives the smallest member's root order independent of the join
// order (deterministic component ids). Not thread-safe.
#pragma once

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace symscan {

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), std::uint32_t{0}); }
  std::uint32_t Find(std::uint32_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void Join(std::uint32_t a, std::uint32_t b) {
    a = Find(a), b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }
  std::size_t size() const { return parent_.size(); }

 private:
  std::vector<std::uint32_t> parent_;
};

}  // namespace symscan
