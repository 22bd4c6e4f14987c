// refmap-pull: fetches one resource from refmapd's map server (docs/api.md, "refmap-pull"), or
// follows /api/v1/live and writes each new map to a file.
//
//   refmap-pull [--url http://127.0.0.1:8080] [--token T] [-o FILE] RESOURCE
//   refmap-pull live [--map-out FILE.png] [--count N] [--duration S]
//
// Exit status: 0 done; 1 the server refused (its reason on stderr) or closed the live stream
// early; 2 usage error; 3 no connection, timeout or a file that cannot be written.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/core/detail/base64.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/program_options.hpp>
#include <charconv>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <future>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "daemon/http/completion_future.hpp"
#include "version/build_info.hpp"

namespace po = boost::program_options;
namespace net = boost::asio;
namespace beast = boost::beast;
namespace bhttp = boost::beast::http;
namespace websocket = boost::beast::websocket;
using tcp = net::ip::tcp;
namespace http = refmap::daemon::http;

namespace {

constexpr std::array<std::string_view, 9> kResources{
    "map.pgm", "map.yaml", "map.png", "objects", "status", "trajectory", "scan", "map3d.bt", "cloud.pcd"};

struct Failure {
  int exit_code;
  std::string message;
};

struct Url {
  std::string host;
  std::string port;
};

// http://HOST[:PORT][/]: the server's root; the API paths are fixed.
std::optional<Url> parse_url(std::string_view url) {
  constexpr std::string_view kScheme = "http://";
  if (!url.starts_with(kScheme)) return std::nullopt;
  url.remove_prefix(kScheme.size());
  if (const auto slash = url.find('/'); slash != std::string_view::npos) {
    if (url.substr(slash) != "/") return std::nullopt;
    url = url.substr(0, slash);
  }
  Url out;
  std::string_view host = url, port = "80";
  if (url.starts_with('[')) {  // [IPv6]:port
    const auto close = url.find(']');
    if (close == std::string_view::npos) return std::nullopt;
    host = url.substr(1, close - 1);
    const std::string_view rest = url.substr(close + 1);
    if (!rest.empty()) {
      if (!rest.starts_with(':')) return std::nullopt;
      port = rest.substr(1);
    }
  } else if (const auto colon = url.rfind(':'); colon != std::string_view::npos) {
    host = url.substr(0, colon);
    port = url.substr(colon + 1);
  }
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (host.empty() || ec != std::errc() || end != port.data() + port.size() || value > 65535) {
    return std::nullopt;
  }
  out.host = host;
  out.port = port;
  return out;
}

// Written beside the target, flushed to disk, then renamed over it: a reader sees the old file
// or the new one, never half of one.
void write_atomically(const std::filesystem::path& path, std::string_view bytes) {
  const std::filesystem::path tmp =
      path.parent_path() / ("." + path.filename().string() + ".tmp" + std::to_string(::getpid()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Failure{3, "cannot write " + tmp.string() + ": " + std::strerror(errno)};
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw Failure{3, "cannot write " + tmp.string() + ": " + why};
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  std::error_code ec;
  if (synced) std::filesystem::rename(tmp, path, ec);
  if (!synced || ec) {
    ::unlink(tmp.c_str());
    throw Failure{3, "cannot write " + path.string() + ": " + (ec ? ec.message() : "fsync failed")};
  }
}

class Client {
 public:
  Client(Url url, std::chrono::seconds timeout)
      : url_(std::move(url)), timeout_(timeout), work_(net::make_work_guard(ioc_)),
        thread_([this] { ioc_.run(); }) {}
  ~Client() {
    work_.reset();
    ioc_.stop();
    thread_.join();
  }

  bhttp::response<bhttp::string_body> get(const std::string& target, const std::string& token) {
    beast::tcp_stream stream(ioc_);
    connect(stream);
    bhttp::request<bhttp::empty_body> req{bhttp::verb::get, target, 11};
    req.set(bhttp::field::host, url_.host);
    req.set(bhttp::field::user_agent, "refmap-pull");
    if (!token.empty()) req.set(bhttp::field::authorization, "Bearer " + token);
    stream.expires_after(timeout_);
    await(bhttp::async_write(stream, req, http::use_completion), "send the request");
    beast::flat_buffer buffer;
    bhttp::response_parser<bhttp::string_body> parser;
    parser.body_limit(1ull << 32);
    await(bhttp::async_read(stream, buffer, parser, http::use_completion), "read the answer");
    return parser.release();
  }

  websocket::stream<beast::tcp_stream> live(const std::string& token) {
    websocket::stream<beast::tcp_stream> ws(ioc_);
    connect(beast::get_lowest_layer(ws));
    beast::get_lowest_layer(ws).expires_never();
    websocket::stream_base::timeout t =
        websocket::stream_base::timeout::suggested(beast::role_type::client);
    t.handshake_timeout = timeout_;
    ws.set_option(t);
    ws.set_option(websocket::stream_base::decorator([token](websocket::request_type& req) {
      req.set(bhttp::field::user_agent, "refmap-pull");
      if (!token.empty()) req.set(bhttp::field::authorization, "Bearer " + token);
    }));
    ws.read_message_max(1ull << 30);
    await(ws.async_handshake(url_.host + ":" + url_.port, "/api/v1/live", http::use_completion),
          "open /api/v1/live");
    return ws;
  }

  // The loop thread's outcome as a value (use_completion): the error is thrown here, on the
  // waiting thread, so no exception object is shared between the threads.
  template <typename T>
  auto await(std::future<T> f, const std::string& what)
      -> decltype(http::value_or_throw(std::declval<T>())) {
    try {
      return http::value_or_throw(f.get());
    } catch (const boost::system::system_error& e) {
      throw Failure{3, "cannot " + what + " at " + url_.host + ":" + url_.port + ": " +
                           e.code().message()};
    }
  }

 private:
  void connect(beast::tcp_stream& stream) {
    tcp::resolver resolver(ioc_);
    const auto endpoints = await(resolver.async_resolve(url_.host, url_.port, http::use_completion),
                                 "resolve the host");
    stream.expires_after(timeout_);
    await(stream.async_connect(endpoints, http::use_completion), "connect");
  }

  Url url_;
  std::chrono::seconds timeout_;
  net::io_context ioc_;
  net::executor_work_guard<net::io_context::executor_type> work_;
  std::thread thread_;
};

std::string server_reason(const bhttp::response<bhttp::string_body>& res) {
  const auto j = nlohmann::json::parse(res.body(), nullptr, false);
  std::string reason = std::to_string(res.result_int()) + " " + std::string(res.reason());
  if (j.is_object() && j.contains("reason") && j["reason"].is_string()) {
    reason += ": " + j["reason"].get<std::string>();
  }
  return reason;
}

int fetch(Client& client, const std::string& resource, const std::string& token,
          const std::string& out) {
  const auto res = client.get("/api/v1/" + resource, token);
  if (res.result_int() < 200 || res.result_int() >= 300) {
    throw Failure{1, resource + ": " + server_reason(res)};
  }
  if (out.empty() || out == "-") {
    std::cout.write(res.body().data(), static_cast<std::streamsize>(res.body().size()));
    std::cout.flush();
  } else {
    write_atomically(out, res.body());
  }
  return 0;
}

std::string decode_base64(const std::string& text) {
  namespace b64 = beast::detail::base64;
  std::string out(b64::decoded_size(text.size()), '\0');
  out.resize(b64::decode(out.data(), text.data(), text.size()).first);
  return out;
}

int follow(Client& client, const std::string& token, const std::string& map_out, int count,
           double duration_s) {
  auto ws = client.live(token);
  const auto until = duration_s > 0 ? std::chrono::steady_clock::now() +
                                          std::chrono::milliseconds(static_cast<std::int64_t>(
                                              duration_s * 1000.0))
                                    : std::chrono::steady_clock::time_point::max();
  int maps = 0;
  while (count <= 0 || maps < count) {
    beast::flat_buffer buffer;
    auto f = ws.async_read(buffer, http::use_completion);
    if (until != std::chrono::steady_clock::time_point::max() &&
        f.wait_until(until) != std::future_status::ready) {
      beast::get_lowest_layer(ws).cancel();
      f.wait();
      return 0;  // the time is up
    }
    try {
      f.get();
    } catch (const boost::system::system_error& e) {
      const auto reason = ws.reason();
      if (reason.code != websocket::close_code::none) {
        throw Failure{1, "the server closed the stream: " + std::to_string(reason.code) + " " +
                             std::string(reason.reason.data(), reason.reason.size())};
      }
      throw Failure{3, std::string("the stream broke: ") + e.code().message()};
    }
    const auto frame = nlohmann::json::parse(beast::buffers_to_string(buffer.data()), nullptr, false);
    if (frame.is_object() && frame.value("type", "") == "map3d") {  // a 3D daemon's sweeps
      std::cout << "map3d version=" << frame.value("version", 0ull) << " sweeps="
                << frame.value("sweeps", 0ull) << " occupied_voxels="
                << frame.value("occupied_voxels", 0ull) << std::endl;
      continue;
    }
    if (!frame.is_object() || frame.value("type", "") != "map") continue;
    ++maps;
    if (!map_out.empty()) write_atomically(map_out, decode_base64(frame.value("png_base64", "")));
    std::cout << "map version=" << frame.value("version", 0ull) << " scans="
              << frame.value("scans", 0ull) << " width=" << frame.value("width", 0)
              << " height=" << frame.value("height", 0) << " resolution="
              << frame.value("resolution", 0.0) << std::endl;
  }
  try {
    client.await(ws.async_close(websocket::close_code::normal, http::use_completion), "close");
  } catch (const Failure&) {
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string url = "http://127.0.0.1:8080", token, out, map_out, resource;
  int count = 0, timeout_s = 30;
  double duration_s = 0.0;
  po::options_description options("refmap-pull [options] map.pgm|map.yaml|map.png|objects|status|trajectory|scan|map3d.bt|cloud.pcd|live");
  options.add_options()
      ("help,h", "this help")
      ("version", "print the version and build, then exit")
      ("url", po::value(&url)->default_value(url), "the server (http://HOST:PORT)")
      ("token", po::value(&token), "bearer token, if the server wants one")
      ("output,o", po::value(&out), "write to FILE (atomically) instead of stdout")
      ("map-out", po::value(&map_out), "live: write each new map to FILE.png (atomically)")
      ("count", po::value(&count)->default_value(0), "live: stop after N maps (0: no limit)")
      ("duration", po::value(&duration_s)->default_value(0.0), "live: stop after S seconds (0: no limit)")
      ("timeout", po::value(&timeout_s)->default_value(timeout_s), "seconds to wait for the server")
      ("resource", po::value(&resource), "what to fetch");
  po::positional_options_description positional;
  positional.add("resource", 1);
  try {
    po::variables_map vm;
    po::store(po::command_line_parser(argc, argv).options(options).positional(positional).run(), vm);
    po::notify(vm);
    if (vm.count("help")) {
      std::cout << options << "\n";
      return 0;
    }
    if (vm.count("version")) {
      std::cout << refmap::build::version_line("refmap-pull") << '\n';
      return 0;
    }
  } catch (const po::error& e) {
    std::cerr << "refmap-pull: " << e.what() << "\n";
    return 2;
  }
  const bool live = resource == "live";
  if (!live && std::find(kResources.begin(), kResources.end(), resource) == kResources.end()) {
    std::cerr << "refmap-pull: " << (resource.empty() ? "no resource given" : "unknown resource '" + resource + "'")
              << "; one of map.pgm map.yaml map.png objects status trajectory scan map3d.bt cloud.pcd live\n";
    return 2;
  }
  if (count < 0 || duration_s < 0.0 || timeout_s <= 0) {
    std::cerr << "refmap-pull: --count, --duration must be >= 0 and --timeout > 0\n";
    return 2;
  }
  const auto parsed = parse_url(url);
  if (!parsed) {
    std::cerr << "refmap-pull: --url " << url << ": expected http://HOST[:PORT]\n";
    return 2;
  }
  try {
    Client client(*parsed, std::chrono::seconds(timeout_s));
    return live ? follow(client, token, map_out, count, duration_s)
                : fetch(client, resource, token, out);
  } catch (const Failure& f) {
    std::cerr << "refmap-pull: " << f.message << "\n";
    return f.exit_code;
  } catch (const std::exception& e) {
    std::cerr << "refmap-pull: " << e.what() << "\n";
    return 3;
  }
}
