// Per client IP token buckets: `rate` tokens per second up to `burst`; a request takes one.
// Server thread only. The table is bounded: when it is full, buckets that have refilled
// completely (clients that went quiet) are forgotten.
#pragma once

#include <chrono>
#include <cstddef>
#include <map>

#include <boost/asio/ip/address.hpp>

namespace refmap::daemon::http {

class RateLimiter {
 public:
  using Clock = std::chrono::steady_clock;

  RateLimiter(double rate_per_s, double burst, std::size_t max_clients = 4096)
      : rate_(rate_per_s), burst_(burst), max_clients_(max_clients) {}

  struct Decision {
    bool allowed = true;
    int retry_after_s = 0;  // when refused: whole seconds until a token is back (>= 1)
  };
  Decision take(const boost::asio::ip::address& client, Clock::time_point now = Clock::now());

  std::size_t clients() const { return buckets_.size(); }

 private:
  struct Bucket {
    double tokens = 0.0;
    Clock::time_point last;
  };
  void forget_idle(Clock::time_point now);

  double rate_, burst_;
  std::size_t max_clients_;
  std::map<boost::asio::ip::address, Bucket> buckets_;
};

}  // namespace refmap::daemon::http
