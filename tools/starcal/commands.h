#pragma once
// Subcommands of the starcal program: each Add<Command> registers its options on the app and
// returns the function that runs it after parsing (exit code).
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace starcal::cli {

using Runner = std::function<int()>;
// A registered subcommand and the function that runs it.
struct Command {
  CLI::App* app;
  Runner run;
};
// argv of the whole invocation, for provenance.
const std::vector<std::string>& CommandLine();

Command AddSimulate(CLI::App& app);
Command AddIdentify(CLI::App& app);
Command AddCalibrate(CLI::App& app);
Command AddRun(CLI::App& app);
Command AddAttitude(CLI::App& app);
Command AddMap(CLI::App& app);
Command AddAnalyse(CLI::App& app);
Command AddExport(CLI::App& app);
Command AddReport(CLI::App& app);
Command AddDetect(CLI::App& app);
Command AddCatalog(CLI::App& app);
Command AddPlan(CLI::App& app);
// The joint fit over shards as files (run_shard.cc): start camera, one shard's reduction, the step.
Command AddShardStart(CLI::App& app);
Command AddShardReduce(CLI::App& app);
Command AddShardStep(CLI::App& app);

}  // namespace starcal::cli
