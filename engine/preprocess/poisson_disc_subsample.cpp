#include "engine/preprocess/poisson_disc_subsample.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace symscan {

namespace {

// One cache line per grid cell: its key, up to four kept positions inline and, past four, an
// index into the overflow lists.
struct alignas(64) Cell {
  std::uint64_t key;
  float xyz[4][3];
  std::int32_t count;
  std::int32_t overflow;
};

constexpr std::uint64_t kEmptyKey = ~std::uint64_t{0};
constexpr std::size_t kPrefetchPoints = 16;  // visits ahead whose point is fetched
constexpr std::size_t kPrefetchCells = 8;    // visits ahead whose eight cells are fetched

std::uint64_t CellKey(std::int64_t x, std::int64_t y, std::int64_t z) {
  return (static_cast<std::uint64_t>(x) & 0x1fffff) << 42 | (static_cast<std::uint64_t>(y) & 0x1fffff) << 21 |
         (static_cast<std::uint64_t>(z) & 0x1fffff);
}

std::uint64_t Mix(std::uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdull;
  k ^= k >> 33;
  return k;
}

// Open-addressing hash grid of cells of side slightly over 2r: the box [p - r, p + r] around a
// point meets at most two of them per axis, so a query reads 8 cells (27 for side r).
class KeptGrid {
 public:
  KeptGrid(double radius, std::size_t points) : inv_(1.0 / (2.01 * radius)), radius_(radius) {
    std::size_t capacity = 1024;
    while (capacity < points / 8) capacity <<= 1;
    Reset(capacity);
  }

  // Slots of the 8 cells around p (prefetch hints only).
  void Prefetch(const Eigen::Vector3f& p) const {
    std::int64_t c[3];
    Corner(p, c);
    const std::size_t mask = cells_.size() - 1;
    for (int d = 0; d < 8; ++d) __builtin_prefetch(&cells_[Mix(CellKey(c[0] + (d & 1), c[1] + (d >> 1 & 1), c[2] + (d >> 2))) & mask]);
  }

  bool AnyCloserThan(const Eigen::Vector3f& p, float r2) const {
    std::int64_t c[3];
    Corner(p, c);
    for (int d = 0; d < 8; ++d) {
      const Cell* cell = Find(CellKey(c[0] + (d & 1), c[1] + (d >> 1 & 1), c[2] + (d >> 2)));
      if (cell == nullptr) continue;
      const int inline_count = std::min(cell->count, 4);
      for (int k = 0; k < inline_count; ++k) {
        const float dx = cell->xyz[k][0] - p.x(), dy = cell->xyz[k][1] - p.y(), dz = cell->xyz[k][2] - p.z();
        if (dx * dx + dy * dy + dz * dz < r2) return true;
      }
      if (cell->overflow >= 0)
        for (const Eigen::Vector3f& q : overflow_[static_cast<std::size_t>(cell->overflow)])
          if ((q - p).squaredNorm() < r2) return true;
    }
    return false;
  }

  void Insert(const Eigen::Vector3f& p) {
    Cell& cell = FindOrAdd(CellKey(static_cast<std::int64_t>(std::floor(p.x() * inv_)),
                                   static_cast<std::int64_t>(std::floor(p.y() * inv_)),
                                   static_cast<std::int64_t>(std::floor(p.z() * inv_))));
    if (cell.count < 4) {
      for (int a = 0; a < 3; ++a) cell.xyz[cell.count][a] = p[a];
    } else {
      if (cell.overflow < 0) {
        cell.overflow = static_cast<std::int32_t>(overflow_.size());
        overflow_.emplace_back();
      }
      overflow_[static_cast<std::size_t>(cell.overflow)].push_back(p);
    }
    ++cell.count;
    if (2 * used_ > cells_.size()) Grow();
  }

 private:
  // Lowest cell of the 2 x 2 x 2 block covering [p - r, p + r]. The cell side is 2.01 r, so the
  // box fits in two cells per axis with room for the 1e-6 guard against rounding at its low end.
  void Corner(const Eigen::Vector3f& p, std::int64_t c[3]) const {
    for (int a = 0; a < 3; ++a) c[a] = static_cast<std::int64_t>(std::floor((p[a] - radius_) * inv_ - 1e-6));
  }

  const Cell* Find(std::uint64_t key) const {
    const std::size_t mask = cells_.size() - 1;
    for (std::size_t h = Mix(key) & mask;; h = (h + 1) & mask) {
      if (cells_[h].key == key) return &cells_[h];
      if (cells_[h].key == kEmptyKey) return nullptr;
    }
  }

  Cell& FindOrAdd(std::uint64_t key) {
    const std::size_t mask = cells_.size() - 1;
    for (std::size_t h = Mix(key) & mask;; h = (h + 1) & mask) {
      if (cells_[h].key == key) return cells_[h];
      if (cells_[h].key == kEmptyKey) {
        cells_[h].key = key;
        ++used_;
        return cells_[h];
      }
    }
  }

  void Reset(std::size_t capacity) {
    cells_.assign(capacity, Cell{kEmptyKey, {}, 0, -1});
  }

  void Grow() {
    std::vector<Cell> old;
    old.swap(cells_);
    Reset(old.size() * 2);
    const std::size_t mask = cells_.size() - 1;
    for (const Cell& c : old) {
      if (c.key == kEmptyKey) continue;
      std::size_t h = Mix(c.key) & mask;
      while (cells_[h].key != kEmptyKey) h = (h + 1) & mask;
      cells_[h] = c;
    }
  }

  double inv_;
  double radius_;
  std::vector<Cell> cells_;
  std::size_t used_ = 0;
  std::vector<std::vector<Eigen::Vector3f>> overflow_;
};

}  // namespace

Status PoissonDiscOptions::Validate() const {
  if (!(radius > 0) || !std::isfinite(radius)) return InvalidArgumentError("PoissonDiscOptions.radius must be > 0");
  return Status::Ok();
}

StatusOr<std::vector<std::uint32_t>> PoissonDiscSubsample(const std::vector<Eigen::Vector3f>& points,
                                                          const PoissonDiscOptions& options, Progress& progress) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  const std::size_t n = points.size();
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937_64 rng(options.seed);
  std::shuffle(order.begin(), order.end(), rng);
  const float r2 = static_cast<float>(options.radius * options.radius);
  KeptGrid grid(options.radius, n);
  std::vector<std::uint32_t> kept;
  for (std::size_t s = 0; s < n; ++s) {
    if ((s & 0xffff) == 0 && progress.was_interrupted(static_cast<int>(100 * s / std::max<std::size_t>(1, n)))) {
      return CancelledError("PoissonDiscSubsample: cancelled");
    }
    // The visiting order is random, so every visit misses the cache: fetch ahead.
    if (s + kPrefetchPoints < n) __builtin_prefetch(&points[order[s + kPrefetchPoints]]);
    if (s + kPrefetchCells < n) grid.Prefetch(points[order[s + kPrefetchCells]]);
    const std::uint32_t i = order[s];
    if (grid.AnyCloserThan(points[i], r2)) continue;
    grid.Insert(points[i]);
    kept.push_back(i);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

}  // namespace symscan
