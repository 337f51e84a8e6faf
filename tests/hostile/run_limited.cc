#include "run_limited.h"
#if defined(__SANITIZE_ADDRESS__)
#define STARCAL_RUN_LIMITED_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define STARCAL_RUN_LIMITED_ASAN 1
#endif
#endif

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace starcal::testing {

namespace {
std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

LimitedRun RunLimited(const std::vector<std::string>& args, const std::string& work_dir, int seconds,
                      long memory_mib, const std::string& stdout_path, long file_size_kib) {
  const std::string out_path = stdout_path.empty() ? work_dir + "/.stdout" : stdout_path;
  const std::string err_path = work_dir + "/.stderr";
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out < 0 || err < 0) ::_exit(126);
    ::dup2(out, STDOUT_FILENO);
    ::dup2(err, STDERR_FILENO);
    const int null_in = ::open("/dev/null", O_RDONLY);
    if (null_in >= 0) ::dup2(null_in, STDIN_FILENO);
    if (::chdir(work_dir.c_str()) != 0) ::_exit(126);
    // An address-space cap cannot apply to a sanitized program: ASan reserves terabytes of
    // shadow address space at start-up. The sanitized suite checks the rest (time, exit code,
    // message, no output); the normal suite checks the memory cap.
#ifndef STARCAL_RUN_LIMITED_ASAN
    const rlim_t bytes = static_cast<rlim_t>(memory_mib) << 20;
    const struct rlimit limit = {bytes, bytes};
    ::setrlimit(RLIMIT_AS, &limit);
#endif
    if (file_size_kib > 0) {
      const rlim_t file_bytes = static_cast<rlim_t>(file_size_kib) << 10;
      const struct rlimit file_limit = {file_bytes, file_bytes};
      ::signal(SIGXFSZ, SIG_IGN);  // the write fails with EFBIG instead of killing the process
      ::setrlimit(RLIMIT_FSIZE, &file_limit);
    }
    ::setenv("MALLOC_ARENA_MAX", "2", 1);  // glibc reserves 64 MiB of address space per arena
    ::alarm(static_cast<unsigned>(seconds));  // survives exec: SIGALRM ends a hang
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  struct rusage usage = {};
  ::wait4(pid, &status, 0, &usage);
  LimitedRun r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.max_rss_kib = usage.ru_maxrss;
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  if (stdout_path.empty()) r.out = Slurp(out_path);
  r.err = Slurp(err_path);
  ::unlink(err_path.c_str());
  if (stdout_path.empty()) ::unlink(out_path.c_str());
  return r;
}

}  // namespace starcal::testing
