// starcal: geometric calibration of star trackers from images of the real sky.
// Thin CLI: parses options, calls the library, turns errors into one line and an exit code
// (SPEC section 6: 0 success, 1 bad input or failed work, 2 wrong options, 3 nothing could
// be identified). A command that fails leaves its --out as it found it (core/output_set.h).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <new>
#include <optional>

#include <glog/logging.h>

#include "commands.h"
#include "common.h"
#include "starcal/core/error.h"
#include "starcal/core/file_checksum.h"
#include "starcal/core/output_set.h"

namespace starcal::cli {
namespace {
std::vector<std::string> g_argv;

// The --out of the command that was parsed (a folder, or the file of map/export), if any.
std::string OutPathOf(const CLI::App* sub) {
  const CLI::Option* out = sub->get_option_no_throw("--out");
  if (out == nullptr || out->count() == 0) return "";
  return out->results().empty() ? "" : out->results().front();
}

// "unknown subcommand 'X' (one of: ...)" when the first argument names no subcommand.
std::optional<std::string> UnknownSubcommand(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return std::nullopt;
  std::string names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    if (sub->get_name() == argv[1]) return std::nullopt;
    names += (names.empty() ? "" : ", ") + sub->get_name();
  }
  return "unknown subcommand '" + std::string(argv[1]) + "' (one of: " + names + ")";
}

// Runs the parsed command; a failure (exception or non-zero exit) discards its outputs.
int RunCommand(const Command& c) {
  const std::string out = OutPathOf(c.app);
  std::optional<OutputSet> outputs;
  if (!out.empty()) outputs.emplace(out);
  auto fail = [&](int code, const std::string& message) {
    if (!message.empty()) std::fprintf(stderr, "starcal: %s\n", message.c_str());
    if (outputs) outputs->Discard();
    return code;
  };
  try {
    const int code = c.run();
    // Standard output (map without --out, summaries) must have reached its file or pipe.
    if (std::fflush(stdout) != 0 || std::ferror(stdout))
      return fail(1, std::string("standard output: write error: ") + std::strerror(errno));
    return code == 0 ? 0 : fail(code, "");
  } catch (const NothingIdentifiedError& e) {
    return fail(3, e.what());
  } catch (const OptionsError& e) {
    return fail(2, e.what());
  } catch (const Error& e) {
    return fail(1, e.what());
  } catch (const std::bad_alloc&) {
    return fail(1, "out of memory (an input larger than the memory available?)");
  } catch (const std::filesystem::filesystem_error& e) {
    const std::string path = e.path1().empty() ? "" : e.path1().string() + ": ";
    return fail(1, path + e.code().message());
  } catch (const std::exception& e) {
    return fail(1, std::string("internal error: ") + e.what());
  }
}

}  // namespace
const std::vector<std::string>& CommandLine() { return g_argv; }
}  // namespace starcal::cli

int main(int argc, char** argv) {
  using namespace starcal::cli;
  for (int i = 0; i < argc; ++i) g_argv.emplace_back(argv[i]);
  // Ceres logs through glog (dozens of lines when a solve goes wrong); starcal reports every
  // failure itself in one line, so only glog's FATAL messages (a crash) remain, and no log files.
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = google::GLOG_FATAL;
  google::InitGoogleLogging(argv[0]);
  // Every command that reads a manifest checksums its inputs (provenance): a FITS image is hashed
  // as it is read, so its checksum does not read the file a second time.
  starcal::SetRememberReadChecksums(true);
  CLI::App app{"starcal " STARCAL_VERSION
               ": geometric calibration of star trackers from images of the real starry sky"};
  app.require_subcommand(1);
  app.set_version_flag("--version", STARCAL_VERSION);
  const std::vector<Command> commands = {AddSimulate(app), AddIdentify(app), AddCalibrate(app),
                                         AddRun(app), AddAttitude(app), AddMap(app), AddAnalyse(app), AddExport(app), AddReport(app), AddDetect(app), AddCatalog(app), AddPlan(app),
                                         AddShardStart(app), AddShardReduce(app), AddShardStep(app)};
  for (const Command& c : commands)  // the commands that read a manifest
    for (const char* name : {"detect", "identify", "calibrate", "run", "attitude", "analyse", "shard-start", "shard-reduce"})
      if (c.app->get_name() == name) AddLenientFlag(c.app);
  if (const auto unknown = UnknownSubcommand(app, argc, argv)) {
    std::fprintf(stderr, "starcal: %s\n", unknown->c_str());
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    std::fprintf(stderr, "starcal: %s (see starcal --help)\n", msg.c_str());
    return 2;
  }
  for (const auto& c : commands)
    if (c.app->parsed()) return RunCommand(c);
  return 2;
}
