// starcal: geometric calibration of star trackers from images of the real sky.
// Thin CLI: parses options, calls the library, turns errors into one line and an exit code.
#include <cstdio>

#include "commands.h"
#include "starcal/core/error.h"

namespace starcal::cli {
namespace {
std::vector<std::string> g_argv;
}
const std::vector<std::string>& CommandLine() { return g_argv; }
}  // namespace starcal::cli

int main(int argc, char** argv) {
  using namespace starcal::cli;
  for (int i = 0; i < argc; ++i) g_argv.emplace_back(argv[i]);
  CLI::App app{"starcal " STARCAL_VERSION
               ": geometric calibration of star trackers from images of the real starry sky"};
  app.require_subcommand(1);
  app.set_version_flag("--version", STARCAL_VERSION);
  const std::vector<Command> commands = {AddSimulate(app), AddIdentify(app), AddCalibrate(app),
                                         AddRun(app), AddAttitude(app), AddMap(app), AddAnalyse(app), AddExport(app), AddReport(app), AddDetect(app), AddCatalog(app), AddPlan(app)};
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
  try {
    for (const auto& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const starcal::Error& e) {
    std::fprintf(stderr, "starcal: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "starcal: internal error: %s\n", e.what());
    return 3;
  }
  return 2;
}
