// An Asio operation awaited from another thread as a std::future of a plain value: the error
// code and the result cross threads, and the caller throws a boost::system::system_error on its
// own thread. (net::use_future hands the error over as a std::exception_ptr instead; its
// reference count lives in libstdc++'s uninstrumented code, so ThreadSanitizer cannot see the
// hand-over and reports the exception's release on the I/O thread as a race: docs/testing.md.)
#pragma once

#include <boost/asio/use_future.hpp>
#include <boost/system/error_code.hpp>
#include <boost/system/system_error.hpp>
#include <future>
#include <utility>

namespace refmap::daemon::http {

// How an operation with no result (connect, handshake, close) ended.
struct Completion {
  boost::system::error_code ec;
};
// How an operation with a result (bytes transferred, resolved endpoints) ended.
template <typename T>
struct CompletionWith {
  boost::system::error_code ec;
  T value;
};

// Runs on the I/O thread; never throws, so no exception_ptr is made.
struct ToCompletion {
  Completion operator()(boost::system::error_code ec) const noexcept { return {ec}; }
  template <typename T>
  CompletionWith<T> operator()(boost::system::error_code ec, T value) const {
    return {ec, std::move(value)};
  }
};

// The completion token: `stream.async_read_some(buffer, use_completion)` gives a
// std::future<CompletionWith<std::size_t>>.
inline const auto use_completion = boost::asio::use_future(ToCompletion{});

// The result, or the error thrown as a system_error on the calling thread.
inline void value_or_throw(Completion c) {
  if (c.ec) throw boost::system::system_error(c.ec);
}
template <typename T>
T value_or_throw(CompletionWith<T> c) {
  if (c.ec) throw boost::system::system_error(c.ec);
  return std::move(c.value);
}

}  // namespace refmap::daemon::http
