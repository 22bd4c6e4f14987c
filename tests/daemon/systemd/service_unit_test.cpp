// The unit file and `cmake --install`, checked with the real tools: systemd-analyze and cmake.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace refmap::systemd {
namespace {

namespace fs = std::filesystem;

struct Command {
  int status = -1;  // exit status, -1 when it did not exit normally
  std::string output;  // stdout and stderr
};

Command run(const std::string& command) {
  Command r;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  while (const std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) r.output.append(buffer, n);
  const int status = ::pclose(pipe);
  if (WIFEXITED(status)) r.status = WEXITSTATUS(status);
  return r;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// "[Section]" -> key -> every value it is given, in order; comments and blank lines dropped.
using Unit = std::map<std::string, std::map<std::string, std::vector<std::string>>>;

Unit parse_unit(const std::string& text) {
  Unit unit;
  std::string section;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line.front() == '[' && line.back() == ']') {
      section = line.substr(1, line.size() - 2);
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    unit[section][line.substr(0, eq)].push_back(line.substr(eq + 1));
  }
  return unit;
}

// systemd-analyze, when it is there and works in this container; else why not.
std::string analyze_unavailable() {
  const Command version = run("systemd-analyze --version");
  if (version.status != 0) return "systemd-analyze is missing or cannot run: " + version.output;
  return {};
}

#ifdef REFMAP_INSTALL_RULES
const fs::path kBuildTreeUnit = REFMAP_BUILD_TREE_UNIT;
const fs::path kRefmapd = fs::path(REFMAP_BIN_DIR) / "refmapd";

void expect_service_settings(const Unit& unit, const std::string& bindir) {
  ASSERT_TRUE(unit.count("Service"));
  const auto& service = unit.at("Service");
  auto one = [&service](const std::string& key) {
    const auto it = service.find(key);
    if (it == service.end()) return std::string("<missing>");
    return it->second.back();
  };
  EXPECT_EQ(one("Type"), "notify");
  EXPECT_EQ(one("NotifyAccess"), "main");
  EXPECT_EQ(one("ExecStart"), bindir + "/refmapd --config ${CONFIGURATION_DIRECTORY}/refmap.yaml "
                                       "--state-dir ${STATE_DIRECTORY}");
  EXPECT_EQ(one("ExecReload"), std::string(REFMAP_KILL_PROGRAM) + " -HUP $MAINPID");
  EXPECT_TRUE(fs::path(REFMAP_KILL_PROGRAM).is_absolute());
  EXPECT_EQ(one("WatchdogSec"), "10");
  EXPECT_EQ(one("Restart"), "on-failure");
  EXPECT_EQ(one("DynamicUser"), "yes");
  EXPECT_EQ(one("StateDirectory"), "refmap");
  EXPECT_EQ(one("ConfigurationDirectory"), "refmap");
  EXPECT_EQ(one("SupplementaryGroups"), "dialout");
  EXPECT_EQ(one("DevicePolicy"), "closed");
  EXPECT_EQ(service.at("DeviceAllow"), (std::vector<std::string>{"char-ttyUSB rw", "char-ttyACM rw"}));
  EXPECT_EQ(one("CapabilityBoundingSet"), "");
  EXPECT_EQ(one("RestrictAddressFamilies"), "AF_INET AF_INET6 AF_UNIX");
  EXPECT_EQ(one("ProtectSystem"), "strict");
  EXPECT_EQ(one("UMask"), "0077");
  // These would take the serial port away (docs/service.md says why).
  EXPECT_FALSE(service.count("PrivateDevices"));
  EXPECT_FALSE(service.count("PrivateUsers"));
  EXPECT_FALSE(service.count("PrivateNetwork"));
  EXPECT_EQ(unit.at("Install").at("WantedBy").back(), "multi-user.target");
}

TEST(ServiceUnit, BuildTreeCopyHasTheDocumentedSettings) {
  ASSERT_TRUE(fs::exists(kBuildTreeUnit)) << kBuildTreeUnit;
  expect_service_settings(parse_unit(slurp(kBuildTreeUnit)), REFMAP_BIN_DIR);
}

TEST(ServiceUnit, SystemdAnalyzeVerifyPasses) {
  if (const auto why = analyze_unavailable(); !why.empty()) GTEST_SKIP() << why;
  if (!fs::exists(kRefmapd)) GTEST_SKIP() << kRefmapd << " is not built (verify checks ExecStart's binary)";
  const Command verify = run("systemd-analyze verify --man=no '" + kBuildTreeUnit.string() + "'");
  EXPECT_EQ(verify.status, 0) << verify.output;
  EXPECT_EQ(verify.output, "") << "systemd-analyze verify complained";
}

TEST(ServiceUnit, SecurityExposureIsLow) {
  if (const auto why = analyze_unavailable(); !why.empty()) GTEST_SKIP() << why;
  const Command security = run("systemd-analyze security --offline=yes '" + kBuildTreeUnit.string() + "'");
  const std::regex overall(R"(Overall exposure level for refmapd\.service: ([0-9.]+) (\w+))");
  std::smatch m;
  if (security.status != 0 && !std::regex_search(security.output, m, overall))
    GTEST_SKIP() << "systemd-analyze security --offline=yes cannot run here: " << security.output;
  ASSERT_TRUE(std::regex_search(security.output, m, overall)) << security.output;
  const double exposure = std::stod(m[1].str());
  RecordProperty("exposure", m[1].str());
  std::printf("systemd-analyze security: %s %s\n", m[1].str().c_str(), m[2].str().c_str());
  // docs/service.md reports the figure; a change to the unit that loosens it must be meant.
  EXPECT_LE(exposure, 2.0) << security.output;
}

// Installs into a fresh directory and returns where a destination (relative to the prefix, or
// absolute) landed. With an absolute destination (prefix /usr puts the configuration in /etc)
// the install is staged under DESTDIR so that the test never writes outside its directory.
class InstallTree {
 public:
  explicit InstallTree(const std::string& what) {
    std::string pattern = (fs::temp_directory_path() / "refmap-install-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    root_ = pattern;
    prefix_ = root_ / "prefix";
    for (const char* d : {REFMAP_UNIT_DESTINATION, REFMAP_CONFIG_DESTINATION, REFMAP_SCENES_DESTINATION})
      if (fs::path(d).is_absolute()) destdir_ = root_ / "stage";
    const std::string env = destdir_.empty() ? "env -u DESTDIR " : "env DESTDIR='" + destdir_.string() + "' ";
    result_ = run(env + "'" REFMAP_CMAKE_COMMAND "' --install '" REFMAP_BUILD_DIR "' --prefix '" +
                  prefix_.string() + "'" + what);
  }
  ~InstallTree() {
    std::error_code ignored;
    fs::remove_all(root_, ignored);
  }
  InstallTree(const InstallTree&) = delete;
  InstallTree& operator=(const InstallTree&) = delete;

  const Command& result() const { return result_; }
  const fs::path& prefix() const { return prefix_; }
  bool staged() const { return !destdir_.empty(); }
  fs::path at(const fs::path& destination) const {
    const fs::path full = destination.is_absolute() ? destination : prefix_ / destination;
    return destdir_.empty() ? full : destdir_ / full.relative_path();
  }

 private:
  fs::path root_, prefix_, destdir_;
  Command result_;
};

void expect_service_files(const InstallTree& tree) {
  const fs::path unit = tree.at(REFMAP_UNIT_DESTINATION) / "refmapd.service";
  ASSERT_TRUE(fs::exists(unit)) << unit << "\n" << tree.result().output;
  // Written at install time: the binary directory of the prefix in force then.
  expect_service_settings(parse_unit(slurp(unit)), (tree.prefix() / REFMAP_BINDIR_DESTINATION).string());

  const fs::path source(REFMAP_SOURCE_DIR);
  const fs::path config = tree.at(REFMAP_CONFIG_DESTINATION) / "refmap.yaml";
  ASSERT_TRUE(fs::exists(config)) << config;
  EXPECT_EQ(slurp(config), slurp(source / "config/refmap.yaml"));

  int scenes = 0;
  for (const auto& entry : fs::directory_iterator(source / "config/scenes")) {
    if (entry.path().extension() != ".yaml") continue;
    ++scenes;
    const fs::path installed = tree.at(REFMAP_SCENES_DESTINATION) / entry.path().filename();
    ASSERT_TRUE(fs::exists(installed)) << installed;
    EXPECT_EQ(slurp(installed), slurp(entry.path()));
  }
  EXPECT_GE(scenes, 3);  // corridor-glass, drive-by, office-mirror at least
  EXPECT_TRUE(fs::exists(tree.at(REFMAP_SCENES_DESTINATION) / "corridor-glass.yaml"));
}

TEST(Install, ServiceComponentPutsUnitConfigurationAndScenesWhereDocumented) {
  const InstallTree tree(" --component " REFMAP_SERVICE_COMPONENT);
  ASSERT_EQ(tree.result().status, 0) << tree.result().output;
  expect_service_files(tree);
  // Only that component: no binaries.
  EXPECT_FALSE(fs::exists(tree.at(REFMAP_BINDIR_DESTINATION) / "refmapd"));
}

TEST(Install, FullInstallGivesAServiceSystemdAccepts) {
  if (!fs::exists(kRefmapd)) GTEST_SKIP() << kRefmapd << " is not built";
  const InstallTree tree("");
  if (tree.result().status != 0 &&
      tree.result().output.find("file INSTALL cannot find") != std::string::npos) {
    GTEST_SKIP() << "not every executable is built here (a full install needs them all):\n"
                 << tree.result().output;
  }
  ASSERT_EQ(tree.result().status, 0) << tree.result().output;
  expect_service_files(tree);
  const fs::path refmapd = tree.at(REFMAP_BINDIR_DESTINATION) / "refmapd";
  ASSERT_TRUE(fs::exists(refmapd));
  EXPECT_EQ(::access(refmapd.c_str(), X_OK), 0);
  if (tree.staged()) return;  // the unit names the unstaged path
  if (const auto why = analyze_unavailable(); !why.empty()) GTEST_SKIP() << why;
  const fs::path unit = tree.at(REFMAP_UNIT_DESTINATION) / "refmapd.service";
  const Command verify = run("systemd-analyze verify --man=no '" + unit.string() + "'");
  EXPECT_EQ(verify.status, 0) << verify.output;
  EXPECT_EQ(verify.output, "");
}
#else
TEST(ServiceUnit, NeedsTheInstallRules) {
  GTEST_SKIP() << "cmake/RefmapInstall.cmake is not included by this build";
}
#endif

}  // namespace
}  // namespace refmap::systemd
