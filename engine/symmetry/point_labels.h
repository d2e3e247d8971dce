// PointLabels: the labels of the scan points one validated symmetry claims, out of a scan of
// size() points. It reads like a dense per-point vector (operator[] gives -1 where a point is
// unlabelled) but stores only the labelled points: a candidate claims a small part of the
// scan, and a city-scale scan is validated many times, so a validation's cost follows what it
// claims, not the scan's size. Immutable once built; concurrent const calls are safe.
//
// LabelScratch: the dense array a validation writes while it grows, borrowed from a pool (one
// per ValidationIndex) and cleared only where it was set when given back.
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <utility>
#include <vector>

namespace symscan {

class PointLabels {
 public:
  PointLabels() = default;
  // `entries`: (point, label) with distinct points below `scan_size` and labels >= 0, in any
  // order.
  PointLabels(std::size_t scan_size, std::vector<std::pair<std::uint32_t, std::int32_t>> entries);

  std::size_t size() const { return size_; }  // scan points
  std::size_t labelled() const { return points_.size(); }
  // The label of scan point p, -1 if it has none (O(log labelled())).
  std::int32_t operator[](std::size_t p) const;
  const std::vector<std::uint32_t>& points() const { return points_; }  // labelled, ascending
  const std::vector<std::int32_t>& labels() const { return labels_; }   // theirs, same order
  std::vector<std::int32_t> Dense() const;  // one label per scan point
  bool operator==(const PointLabels&) const = default;

 private:
  std::size_t size_ = 0;
  std::vector<std::uint32_t> points_;
  std::vector<std::int32_t> labels_;
};

// Dense label arrays kept for reuse; thread-safe.
class LabelPool {
 public:
  std::vector<std::int32_t> Take(std::size_t size);  // all -1, at least `size` long
  void Give(std::vector<std::int32_t> labels);       // must be all -1 again
 private:
  std::mutex mu_;
  std::vector<std::vector<std::int32_t>> free_;
};

// One dense array from `pool` for the scope of one validation.
class LabelScratch {
 public:
  LabelScratch(LabelPool& pool, std::size_t size) : pool_(pool), labels_(pool.Take(size)) {}
  ~LabelScratch();
  LabelScratch(const LabelScratch&) = delete;
  LabelScratch& operator=(const LabelScratch&) = delete;

  std::int32_t operator[](std::uint32_t p) const { return labels_[p]; }
  void Set(std::uint32_t p, std::int32_t label);  // p must be unlabelled; label >= 0
  // What was set, as PointLabels over a scan of `scan_size` points.
  PointLabels Labels(std::size_t scan_size) const;

 private:
  LabelPool& pool_;
  std::vector<std::int32_t> labels_;
  std::vector<std::uint32_t> set_;
};

}  // namespace symscan
