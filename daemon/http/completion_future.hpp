// An Asio operation awaited from another thread as a std::future of a plain value: the error
// code and the result cross threads, and the caller throws a boost::system::system_error on its
// own thread. Two things net::use_future gets wrong for that under ThreadSanitizer
// (docs/testing.md): it hands an error over as a std::exception_ptr, whose reference count lives
// in libstdc++'s uninstrumented code; and its handler's associated executor is the system
// executor, so Beast posts the finished operation there and its state (which owns the stream's
// implementation) is destroyed on a system_context thread that nobody joins, while the awaiting
// thread tears the stream and its io_context down. use_completion's handler has no executor of
// its own: it runs, and is destroyed, on the I/O object's thread.
#pragma once

#include <boost/asio/async_result.hpp>
#include <boost/system/error_code.hpp>
#include <boost/system/system_error.hpp>
#include <future>
#include <memory>
#include <type_traits>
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
struct UseCompletion {};
inline constexpr UseCompletion use_completion{};

// The handler behind the token: sets the promise with the operation's outcome.
template <typename Result>
class CompletionHandler {
 public:
  explicit CompletionHandler(std::shared_ptr<std::promise<Result>> promise) : promise_(std::move(promise)) {}
  template <typename... Args>
  void operator()(boost::system::error_code ec, Args&&... args) {
    promise_->set_value(ToCompletion{}(ec, std::forward<Args>(args)...));
  }

 private:
  std::shared_ptr<std::promise<Result>> promise_;
};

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

template <typename... Args>
class boost::asio::async_result<refmap::daemon::http::UseCompletion, void(boost::system::error_code, Args...)> {
 public:
  using result_type = decltype(refmap::daemon::http::ToCompletion{}(std::declval<boost::system::error_code>(),
                                                                      std::declval<std::decay_t<Args>>()...));
  using return_type = std::future<result_type>;

  template <typename Initiation, typename... InitArgs>
  static return_type initiate(Initiation&& initiation, refmap::daemon::http::UseCompletion, InitArgs&&... args) {
    auto promise = std::make_shared<std::promise<result_type>>();
    return_type future = promise->get_future();
    std::forward<Initiation>(initiation)(refmap::daemon::http::CompletionHandler<result_type>(std::move(promise)),
                                         std::forward<InitArgs>(args)...);
    return future;
  }
};
