#include "server/jobs/job_events.h"

#include <chrono>

namespace symscan::server {

std::int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::uint64_t JobEvents::Subscribe(const std::string& job_id, Listener listener, Closer closer) {
  std::lock_guard lock(mu_);
  const std::uint64_t token = next_++;
  listeners_[token] = Entry{job_id, std::move(listener), std::move(closer)};
  by_job_.emplace(job_id, token);
  return token;
}

void JobEvents::Unsubscribe(std::uint64_t token) {
  std::lock_guard lock(mu_);
  auto it = listeners_.find(token);
  if (it == listeners_.end()) return;
  auto [b, e] = by_job_.equal_range(it->second.job_id);
  for (auto j = b; j != e; ++j)
    if (j->second == token) {
      by_job_.erase(j);
      break;
    }
  listeners_.erase(it);
}

void JobEvents::Publish(const std::string& job_id, const v1::JobEvent& event) {
  std::lock_guard lock(mu_);
  auto [b, e] = by_job_.equal_range(job_id);
  for (auto j = b; j != e; ++j) listeners_[j->second].listener(event);
}

void JobEvents::CloseAll() {
  std::lock_guard lock(mu_);
  for (auto& [token, entry] : listeners_)
    if (entry.closer) entry.closer();
}

}  // namespace symscan::server

namespace symscan::server {

std::vector<std::string> JobEvents::WatchedJobs() {
  std::lock_guard lock(mu_);
  std::vector<std::string> ids;
  for (auto it = by_job_.begin(); it != by_job_.end(); it = by_job_.upper_bound(it->first)) ids.push_back(it->first);
  return ids;
}

}  // namespace symscan::server
