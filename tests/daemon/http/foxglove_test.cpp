// The Foxglove WebSocket protocol (docs/foxglove.md) over loopback with a Beast client of the
// test's own: the handshake, channel list, binary message data with a known grid, bad requests,
// and the slow-client policy. tests/node/foxglove_client_test.js runs the reference client.
#include <gtest/gtest.h>

#include <cstring>

#include "daemon/http/api_server.hpp"
#include "daemon/http/foxglove_messages.hpp"
#include "http_test_support.hpp"

namespace refmap::daemon::http {
namespace {

using namespace testing;

class FoxgloveClient {
 public:
  FoxgloveClient(ClientLoop& loop, std::uint16_t port, std::string target = "/foxglove",
                 std::string subprotocol = "foxglove.websocket.v1", int receive_buffer = 0)
      : ws_(loop.ioc()) {
    auto& sock = beast::get_lowest_layer(ws_).socket();
    sock.open(tcp::v4());
    if (receive_buffer > 0) sock.set_option(net::socket_base::receive_buffer_size(receive_buffer));
    await(beast::get_lowest_layer(ws_).async_connect(
        tcp::endpoint(net::ip::address_v4::loopback(), port), use_completion));
    websocket::stream_base::timeout t{};
    t.handshake_timeout = kDeadline;
    t.idle_timeout = kDeadline;
    t.keep_alive_pings = false;
    ws_.set_option(t);
    ws_.set_option(websocket::stream_base::decorator([subprotocol](websocket::request_type& req) {
      if (!subprotocol.empty())
        req.set(bhttp::field::sec_websocket_protocol, "json, " + subprotocol);
    }));
    ws_.read_message_max(64 << 20);
    await(ws_.async_handshake(response_, "127.0.0.1", target, use_completion));
  }

  struct Frame {
    bool text = false;
    std::string bytes;
  };
  std::optional<Frame> next() {
    beast::flat_buffer buffer;
    try {
      await(ws_.async_read(buffer, use_completion));
    } catch (const std::exception&) {
      return std::nullopt;
    }
    return Frame{ws_.got_text(), beast::buffers_to_string(buffer.data())};
  }
  nlohmann::json next_text() {
    for (;;) {
      auto f = next();
      if (!f) throw std::runtime_error("closed");
      if (f->text) return nlohmann::json::parse(f->bytes);
    }
  }
  void send(const nlohmann::json& j) {
    ws_.text(true);
    await(ws_.async_write(net::buffer(j.dump()), use_completion));
  }
  const websocket::response_type& response() const { return response_; }
  websocket::close_reason close_reason() const { return ws_.reason(); }

 private:
  websocket::stream<beast::tcp_stream> ws_;
  websocket::response_type response_;
};

// opcode 1 | subscription u32 LE | time u64 LE | payload
struct MessageData {
  std::uint32_t subscription = 0;
  std::uint64_t time_ns = 0;
  nlohmann::json message;
};
MessageData decode(const std::string& frame) {
  EXPECT_GE(frame.size(), 13u);
  EXPECT_EQ(static_cast<std::uint8_t>(frame[0]), 1u);
  MessageData m;
  for (int i = 0; i < 4; ++i)
    m.subscription |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(frame[1 + i]))
                      << (8 * i);
  for (int i = 0; i < 8; ++i)
    m.time_ns |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(frame[5 + i])) << (8 * i);
  m.message = nlohmann::json::parse(frame.substr(13));
  return m;
}

std::string base64_decode(const std::string& in) {
  static const std::string chars =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  int bits = 0, value = 0;
  for (char c : in) {
    if (c == '=') break;
    value = (value << 6) | static_cast<int>(chars.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((value >> bits) & 0xff));
    }
  }
  return out;
}

class FoxgloveTest : public ServerTest<> {
 protected:
  std::uint32_t channel_id(const nlohmann::json& advertise, const std::string& topic) {
    for (const auto& c : advertise["channels"]) {
      if (c["topic"] == topic) return c["id"].get<std::uint32_t>();
    }
    ADD_FAILURE() << "no channel " << topic;
    return 0;
  }
};

TEST_F(FoxgloveTest, HandshakeServerInfoAndTheTwoDimensionalChannels) {
  start();
  FoxgloveClient client(loop_, port_);
  EXPECT_EQ(client.response()[bhttp::field::sec_websocket_protocol], "foxglove.websocket.v1");
  const auto info = client.next_text();
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "refmapd");
  const auto advertise = client.next_text();
  ASSERT_EQ(advertise["op"], "advertise");
  std::map<std::string, std::string> topics;
  for (const auto& c : advertise["channels"]) {
    topics[c["topic"]] = c["schemaName"];
    EXPECT_EQ(c["encoding"], "json");
    EXPECT_EQ(c["schemaEncoding"], "jsonschema");
    // The schema is a JSON Schema whose title is the schema name.
    EXPECT_EQ(nlohmann::json::parse(c["schema"].get<std::string>())["title"], c["schemaName"]);
  }
  const std::map<std::string, std::string> expected = {{"/map", "foxglove.Grid"},
                                                       {"/scan/echo0", "foxglove.LaserScan"},
                                                       {"/scan/echo1", "foxglove.LaserScan"},
                                                       {"/scan/echo2", "foxglove.LaserScan"},
                                                       {"/tf", "foxglove.FrameTransform"},
                                                       {"/trajectory", "foxglove.PosesInFrame"},
                                                       {"/objects", "foxglove.SceneUpdate"}};
  EXPECT_EQ(topics, expected);  // no 3D channels without the rig

  // "/" with the subprotocol is the same protocol.
  FoxgloveClient root(loop_, port_, "/");
  EXPECT_EQ(root.next_text()["op"], "serverInfo");
}

TEST_F(FoxgloveTest, AnUpgradeWithoutTheSubprotocolIsNotTaken) {
  start();
  EXPECT_THROW(FoxgloveClient(loop_, port_, "/", ""), std::exception);
}

TEST_F(FoxgloveTest, MapSubscriberGetsTheKnownGridCellForCell) {
  start();
  backend_.publish(snapshot_of(known_grid(), 1));
  FoxgloveClient client(loop_, port_);
  client.next_text();
  const std::uint32_t map = channel_id(client.next_text(), "/map");
  client.send({{"op", "subscribe"}, {"subscriptions", {{{"id", 7}, {"channelId", map}}}}});
  std::optional<FoxgloveClient::Frame> frame;
  while ((frame = client.next()) && frame->text) {
  }
  ASSERT_TRUE(frame);
  const MessageData m = decode(frame->bytes);
  EXPECT_EQ(m.subscription, 7u);
  EXPECT_GT(m.time_ns, 0u);
  const auto& grid = m.message;
  EXPECT_EQ(grid["frame_id"], "map");
  EXPECT_EQ(grid["column_count"], 5);
  EXPECT_EQ(grid["row_stride"], 5);
  EXPECT_EQ(grid["cell_stride"], 1);
  EXPECT_FLOAT_EQ(grid["cell_size"]["x"].get<float>(), 0.05f);
  EXPECT_FLOAT_EQ(grid["pose"]["position"]["x"].get<float>(), -1.0f);
  EXPECT_FLOAT_EQ(grid["pose"]["position"]["y"].get<float>(), 2.0f);
  const std::string cells = base64_decode(grid["data"]);
  // known_grid(), row 0 (lowest y) first: 0 free, 100 occupied, -1 unknown.
  const std::vector<std::int8_t> expected = {0, 0, 0, 0, 0, 0, 100, 0, -1, 0, -1, -1, -1, -1, -1};
  ASSERT_EQ(cells.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i)
    EXPECT_EQ(static_cast<std::int8_t>(cells[i]), expected[i]) << i;
}

TEST_F(FoxgloveTest, BadRequestsGetAStatusAndTheSessionStays) {
  start();
  backend_.publish(snapshot_of(known_grid(), 1));
  FoxgloveClient client(loop_, port_);
  client.next_text();
  const std::uint32_t map = channel_id(client.next_text(), "/map");
  client.send({{"no", "op"}});
  auto s = client.next_text();
  EXPECT_EQ(s["op"], "status");
  EXPECT_EQ(s["level"], 2);
  client.send({{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", 999}}}}});
  s = client.next_text();
  EXPECT_EQ(s["level"], 1);
  EXPECT_NE(s["message"].get<std::string>().find("999"), std::string::npos);
  client.send({{"op", "publish"}});
  EXPECT_EQ(client.next_text()["level"], 2);
  // Still served.
  client.send({{"op", "subscribe"}, {"subscriptions", {{{"id", 2}, {"channelId", map}}}}});
  std::optional<FoxgloveClient::Frame> frame;
  while ((frame = client.next()) && frame->text) {
  }
  ASSERT_TRUE(frame);
  EXPECT_EQ(decode(frame->bytes).subscription, 2u);
}

TEST_F(FoxgloveTest, SlowScanSubscriberIsDroppedThenClosed) {
  HttpOptions options;
  options.live_queue_frames = 16;
  options.live_drop_limit = 40;
  options.feed_poll_hz = 100.0;
  options.live_scan_rate_hz = 100.0;
  start(options);
  FoxgloveClient slow(loop_, port_, "/foxglove", "foxglove.websocket.v1", /*receive_buffer=*/4096);
  slow.next_text();
  const std::uint32_t scan = channel_id(slow.next_text(), "/scan/echo0");
  slow.send({{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", scan}}}}});
  // It stops reading; full scans (1081 ranges each) pile up until the server gives up.
  static pipeline::MaskedScan s;
  s.beam_count = 1081;
  for (int b = 0; b < 1081; ++b) {
    s.echo_count[static_cast<std::size_t>(b)] = 1;
    s.echoes[static_cast<std::size_t>(b)][0] = {2.5f, 3000.0f, pipeline::EchoLabel::kValid, 0};
  }
  const auto deadline = std::chrono::steady_clock::now() + 90s;
  for (std::uint64_t seq = 0; server_->counters().ws_slow_disconnects.load() == 0 &&
                              std::chrono::steady_clock::now() < deadline;
       ++seq) {
    s.sequence = seq;
    feed_.on_scan(s, slam::ScanResult{});
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_EQ(server_->counters().ws_slow_disconnects.load(), 1u);
  // What was let out, the status naming the loss, then the close with 1008.
  std::optional<nlohmann::json> dropped;
  int scans = 0;
  while (const auto f = slow.next()) {
    if (!f->text) {
      ++scans;
      EXPECT_EQ(decode(f->bytes).message["ranges"].size(), 1081u);
    } else if (auto j = nlohmann::json::parse(f->bytes);
               j["op"] == "status" && j.value("id", "") == "dropped") {
      dropped = j;
    }
  }
  EXPECT_GT(scans, 0);
  ASSERT_TRUE(dropped);
  EXPECT_EQ((*dropped)["level"], 2);
  EXPECT_EQ(slow.close_reason().code, websocket::close_code::policy_error);
}

}  // namespace
}  // namespace refmap::daemon::http
