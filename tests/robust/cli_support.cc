#include "cli_support.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "starcal/core/csv.h"

namespace starcal::robust_testing {

namespace fs = std::filesystem;

std::string StarcalBinary() { return std::string(STARCAL_BINARY_DIR) + "/tools/starcal"; }

bool DefaultCatalogueInstalled() {
  return fs::exists(std::string(STARCAL_DEFAULT_STELLARIUM_DIR) + "/stars_0_0v0_8.cat");
}

std::string ScratchFolder(const std::string& name) {
  struct Cleanup {
    std::vector<std::string> folders;
    ~Cleanup() {
      std::error_code ec;
      for (const auto& f : folders) fs::remove_all(f, ec);
    }
  };
  static Cleanup cleanup;
  const std::string path =
      (fs::temp_directory_path() / ("starcal_robust_" + std::to_string(getpid()) + "_" + name)).string();
  std::error_code ec;
  fs::remove_all(path, ec);
  fs::create_directories(path);
  cleanup.folders.push_back(path);
  return path;
}

Child StartStarcal(const std::vector<std::string>& args, const std::string& log_dir, long max_file_bytes) {
  Child c;
  c.stderr_path = log_dir + "/stderr.txt";
  const std::string stdout_path = log_dir + "/stdout.txt";
  const std::string binary = StarcalBinary();
  std::vector<std::string> argv_strings = {binary};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  c.pid = fork();
  if (c.pid < 0) throw std::runtime_error("fork failed");
  if (c.pid == 0) {
    const int out = open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(c.stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, 1);
    dup2(err, 2);
    if (max_file_bytes > 0) {
      signal(SIGXFSZ, SIG_IGN);  // writes beyond the limit fail with EFBIG instead
      rlimit limit{static_cast<rlim_t>(max_file_bytes), static_cast<rlim_t>(max_file_bytes)};
      setrlimit(RLIMIT_FSIZE, &limit);
    }
    std::vector<char*> argv;
    for (auto& s : argv_strings) argv.push_back(s.data());
    argv.push_back(nullptr);
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  return c;
}

int Wait(const Child& child) {
  int status = 0;
  if (waitpid(child.pid, &status, 0) < 0) return -1;
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WEXITSTATUS(status);
}

int RunStarcal(const std::vector<std::string>& args, const std::string& log_dir, std::string* stderr_text) {
  const Child c = StartStarcal(args, log_dir);
  const int code = Wait(c);
  if (stderr_text) *stderr_text = Slurp(c.stderr_path);
  return code;
}

std::vector<std::string> ListFiles(const std::string& folder) {
  std::vector<std::string> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(folder, ec); it != fs::recursive_directory_iterator(); ++it)
    if (it->is_regular_file()) out.push_back(fs::relative(it->path(), folder).string());
  std::sort(out.begin(), out.end());
  return out;
}

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string ComparableFramesCsv(const std::string& path) {
  const CsvTable t = CsvTable::Read(path);
  const size_t timing = t.Column("identification_ms");
  std::string out;
  auto add_row = [&](const std::vector<std::string>& fields) {
    for (size_t c = 0; c < fields.size(); ++c)
      if (c != timing) out += fields[c] + ",";
    out += "\n";
  };
  add_row(t.header());
  for (size_t r = 0; r < t.num_rows(); ++r) {
    std::vector<std::string> fields;
    for (size_t c = 0; c < t.header().size(); ++c) fields.push_back(t.Field(r, c));
    add_row(fields);
  }
  return out;
}

nlohmann::json ComparableCalibration(const std::string& path) {
  nlohmann::json j = nlohmann::json::parse(Slurp(path));
  j.erase("provenance");
  // Timing: wall-clock seconds anywhere in the tree.
  std::function<void(nlohmann::json&)> strip = [&](nlohmann::json& node) {
    if (node.is_object()) {
      for (const char* key : {"seconds", "solve_seconds", "wall_seconds", "time_s"}) node.erase(key);
      for (auto& [key, value] : node.items()) strip(value);
    } else if (node.is_array()) {
      for (auto& value : node) strip(value);
    }
  };
  strip(j);
  return j;
}

void SimulateSmallSeries(const std::string& folder, int frames, int stars, const std::vector<std::string>& extra) {
  fs::create_directories(folder);
  std::vector<std::string> args = {"simulate", "--preset", "tetra3", "--frames", std::to_string(frames),
                                   "--stars", std::to_string(stars), "--step-deg", "15", "--seed", "11", "--out", folder};
  args.insert(args.end(), extra.begin(), extra.end());
  std::string err;
  if (RunStarcal(args, folder, &err) != 0) throw std::runtime_error("starcal simulate failed: " + err);
}

}  // namespace starcal::robust_testing
