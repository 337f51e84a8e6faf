#pragma once
// Runs a program as the hostile-input tests need: a wall-clock alarm, an address-space limit,
// stdout/stderr to files, and the child's peak resident memory.
#include <string>
#include <vector>

namespace starcal::testing {

struct LimitedRun {
  int exit_code = -1;        // -1 when killed by a signal
  int signal = 0;            // the signal that ended it (SIGALRM: the time limit)
  long max_rss_kib = 0;      // peak resident set (ru_maxrss)
  double seconds = 0;        // wall time
  std::string out, err;      // what it wrote
};

// Runs `args` (args[0] the program) with RLIMIT_AS = `memory_mib` MiB and alarm(`seconds`);
// stdout goes to `stdout_path` (a file, or e.g. /dev/full), stderr is captured. With
// `file_size_kib` > 0, RLIMIT_FSIZE makes every write beyond that size fail ("File too large",
// SIGXFSZ ignored): a full disk.
LimitedRun RunLimited(const std::vector<std::string>& args, const std::string& work_dir, int seconds = 10,
                      long memory_mib = 200, const std::string& stdout_path = "", long file_size_kib = 0);

}  // namespace starcal::testing
