#include "daemon/http/rate_limiter.hpp"

#include <algorithm>
#include <cmath>

namespace refmap::daemon::http {

namespace {
double seconds(RateLimiter::Clock::duration d) { return std::chrono::duration<double>(d).count(); }
}  // namespace

RateLimiter::Decision RateLimiter::take(const boost::asio::ip::address& client,
                                        Clock::time_point now) {
  if (rate_ <= 0.0) return {};
  auto it = buckets_.find(client);
  if (it == buckets_.end()) {
    if (buckets_.size() >= max_clients_) forget_idle(now);
    it = buckets_.emplace(client, Bucket{burst_, now}).first;
  }
  Bucket& b = it->second;
  b.tokens = std::min(burst_, b.tokens + rate_ * std::max(0.0, seconds(now - b.last)));
  b.last = now;
  if (b.tokens >= 1.0) {
    b.tokens -= 1.0;
    return {};
  }
  return {false, std::max(1, static_cast<int>(std::ceil((1.0 - b.tokens) / rate_)))};
}

void RateLimiter::forget_idle(Clock::time_point now) {
  std::erase_if(buckets_, [&](const auto& kv) {
    return kv.second.tokens + rate_ * seconds(now - kv.second.last) >= burst_;
  });
  // Still full (a flood from many addresses): start over rather than grow without bound.
  if (buckets_.size() >= max_clients_) buckets_.clear();
}

}  // namespace refmap::daemon::http
