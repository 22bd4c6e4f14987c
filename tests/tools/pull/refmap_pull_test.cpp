// refmap-pull, the built binary, against a real ApiServer on loopback.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "daemon/http/api_server.hpp"
#include "http_test_support.hpp"

extern char** environ;

namespace refmap::daemon::http {
namespace {

using namespace testing;
namespace fs = std::filesystem;

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A spawned refmap-pull; stdout and stderr go to files in `dir`.
class Pull {
 public:
  Pull(const fs::path& dir, std::vector<std::string> args) : out_(dir / "stdout"), err_(dir / "stderr") {
    args.insert(args.begin(), std::string(REFMAP_BIN_DIR) + "/refmap-pull");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) pid_ = -1;
  }
  ~Pull() {
    if (pid_ > 0 && !status_) {
      ::kill(pid_, SIGKILL);
      wait();
    }
  }
  // Exit status once it ended, nullopt while it runs.
  std::optional<int> poll() {
    if (status_ || pid_ <= 0) return status_;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    return status_;
  }
  int wait() {
    const auto deadline = std::chrono::steady_clock::now() + kDeadline;
    while (!poll() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(5ms);
    if (!status_ && pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
      status_ = -1;
    }
    return *status_;
  }
  std::string out() const { return read_file(out_); }
  std::string err() const { return read_file(err_); }
  bool started() const { return pid_ > 0; }

 private:
  fs::path out_, err_;
  pid_t pid_ = -1;
  std::optional<int> status_;
};

class RefmapPullTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("refmap_pull_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void start(HttpOptions options = {}) {
    options.port = 0;
    server_ = std::make_unique<ApiServer>(options, backend_, nullptr, &trajectory_);
    ASSERT_EQ(server_->start(), "");
    url_ = "http://127.0.0.1:" + std::to_string(server_->port());
  }
  std::vector<std::string> args(std::vector<std::string> rest) {
    rest.insert(rest.begin(), {"--url", url_});
    return rest;
  }

  fs::path dir_;
  TestBackend backend_;
  pipeline::TrajectoryLog trajectory_;
  std::unique_ptr<ApiServer> server_;
  std::string url_;
};

TEST_F(RefmapPullTest, FetchesResourcesToStdoutOrAFile) {
  start();
  backend_.publish(snapshot_of(known_grid(), 5));
  Pull status(dir_, args({"status"}));
  ASSERT_TRUE(status.started());
  ASSERT_EQ(status.wait(), 0) << status.err();
  EXPECT_EQ(nlohmann::json::parse(status.out())["mode"], "test");

  const fs::path pgm = dir_ / "map.pgm", png = dir_ / "map.png", yaml = dir_ / "map.yaml";
  EXPECT_EQ(Pull(dir_, args({"map.pgm", "-o", pgm.string()})).wait(), 0);
  EXPECT_EQ(Pull(dir_, args({"map.png", "-o", png.string()})).wait(), 0);
  EXPECT_EQ(Pull(dir_, args({"map.yaml", "-o", yaml.string()})).wait(), 0);
  EXPECT_EQ(read_file(pgm), slam::to_pgm(known_grid()));
  EXPECT_EQ(read_file(yaml), slam::to_map_yaml(known_grid(), "map.pgm"));
  const auto image = decode_png(read_file(png));
  ASSERT_TRUE(image);
  EXPECT_EQ(image->pixels, known_pixels());
  // Nothing but the three maps is left in the directory (no temporary files).
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.path().extension() == ".tmp" ||
                                                              e.path().filename().string().starts_with(".");
  EXPECT_EQ(files, 0);
}

TEST_F(RefmapPullTest, FailsWithTheServersReason) {
  start();
  Pull pull(dir_, args({"map.png", "-o", (dir_ / "never.png").string()}));
  EXPECT_EQ(pull.wait(), 1);
  EXPECT_NE(pull.err().find("503"), std::string::npos) << pull.err();
  EXPECT_NE(pull.err().find("no map yet"), std::string::npos) << pull.err();
  EXPECT_FALSE(fs::exists(dir_ / "never.png"));

  Pull usage(dir_, args({"nonsense"}));
  EXPECT_EQ(usage.wait(), 2);
  Pull bad_url(dir_, {"--url", "ftp://x", "status"});
  EXPECT_EQ(bad_url.wait(), 2);
  server_->stop();
  Pull refused(dir_, args({"status", "--timeout", "5"}));
  EXPECT_EQ(refused.wait(), 3);
  EXPECT_NE(refused.err().find("cannot connect"), std::string::npos) << refused.err();
}

TEST_F(RefmapPullTest, LiveWritesEachNewMap) {
  HttpOptions options;
  options.live_map_rate_hz = 50.0;
  start(options);
  backend_.publish(snapshot_of(known_grid(), 1));
  const fs::path png = dir_ / "live.png";
  Pull pull(dir_, args({"live", "--map-out", png.string(), "--count", "3"}));
  // Version 1 stays the only one until refmap-pull has printed its first map (a slow start, as
  // under TSan, saw a later version first); then new versions until it has seen three maps.
  const auto deadline = std::chrono::steady_clock::now() + kDeadline;
  while (pull.out().find("map version=") == std::string::npos && !pull.poll() &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  std::uint64_t version = 1;
  while (!pull.poll() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
    backend_.publish(snapshot_of(known_grid(), ++version));
  }
  ASSERT_EQ(pull.wait(), 0) << pull.err();
  std::istringstream lines(pull.out());
  std::string line;
  std::vector<std::string> maps;
  while (std::getline(lines, line)) maps.push_back(line);
  ASSERT_EQ(maps.size(), 3u) << pull.out();
  EXPECT_TRUE(maps[0].starts_with("map version=1 scans=40 width=5 height=3")) << maps[0];
  const auto image = decode_png(read_file(png));
  ASSERT_TRUE(image);
  EXPECT_EQ(image->pixels, known_pixels());
}

TEST_F(RefmapPullTest, LiveStopsAfterTheDuration) {
  start();
  Pull pull(dir_, args({"live", "--duration", "0.5"}));
  EXPECT_EQ(pull.wait(), 0) << pull.err();
  EXPECT_EQ(pull.out(), "");  // no map yet: nothing printed
}

}  // namespace
}  // namespace refmap::daemon::http
