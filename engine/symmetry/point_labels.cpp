#include "engine/symmetry/point_labels.h"

#include <algorithm>

namespace symscan {

PointLabels::PointLabels(std::size_t scan_size, std::vector<std::pair<std::uint32_t, std::int32_t>> entries)
    : size_(scan_size) {
  std::sort(entries.begin(), entries.end());
  points_.reserve(entries.size());
  labels_.reserve(entries.size());
  for (const auto& [p, label] : entries) {
    points_.push_back(p);
    labels_.push_back(label);
  }
}

std::int32_t PointLabels::operator[](std::size_t p) const {
  const auto it = std::lower_bound(points_.begin(), points_.end(), p);
  if (it == points_.end() || *it != p) return -1;
  return labels_[static_cast<std::size_t>(it - points_.begin())];
}

std::vector<std::int32_t> PointLabels::Dense() const {
  std::vector<std::int32_t> out(size_, -1);
  for (std::size_t i = 0; i < points_.size(); ++i) out[points_[i]] = labels_[i];
  return out;
}

std::vector<std::int32_t> LabelPool::Take(std::size_t size) {
  std::vector<std::int32_t> out;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!free_.empty()) {
      out = std::move(free_.back());
      free_.pop_back();
    }
  }
  if (out.size() < size) out.assign(size, -1);
  return out;
}

void LabelPool::Give(std::vector<std::int32_t> labels) {
  std::lock_guard<std::mutex> lock(mu_);
  free_.push_back(std::move(labels));
}

LabelScratch::~LabelScratch() {
  for (std::uint32_t p : set_) labels_[p] = -1;
  pool_.Give(std::move(labels_));
}

void LabelScratch::Set(std::uint32_t p, std::int32_t label) {
  labels_[p] = label;
  set_.push_back(p);
}

PointLabels LabelScratch::Labels(std::size_t scan_size) const {
  std::vector<std::pair<std::uint32_t, std::int32_t>> entries;
  entries.reserve(set_.size());
  for (std::uint32_t p : set_) entries.emplace_back(p, labels_[p]);
  return PointLabels(scan_size, std::move(entries));
}

}  // namespace symscan
