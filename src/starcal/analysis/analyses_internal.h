#pragma once
// Internal pieces of RunAnalyses (analyses.cc, analyses_maps.cc): each writes its files and
// returns its summary block ({"status": "ok"|"skipped", "reason": ...}).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/analysis/analyses.h"
#include "starcal/core/csv.h"

namespace starcal::analysis::internal {

// Output folder and the list of files written.
struct Output {
  std::string dir;                 // <out_dir>/analysis
  std::vector<std::string>* files;
  void Write(const std::string& name, const std::string& text) const;
};

nlohmann::json Skipped(const std::string& reason);

nlohmann::json FieldFillAnalysis(const AnalysisInput& in, const AnalysisOptions& o, const Output& out);
nlohmann::json TemperatureSection(const AnalysisInput& in, const AnalysisOptions& o, const Output& out,
                                  AnalysisOutcome* outcome);
nlohmann::json RepeatabilitySection(const AnalysisInput& in, const std::string& sensor, const Output& out);
nlohmann::json TemperatureMapsSection(const AnalysisInput& in, const AnalysisOptions& o, const std::string& sensor,
                                      const Output& out);
nlohmann::json SpectralClassSection(const AnalysisInput& in, const AnalysisOptions& o, const Output& out,
                                    AnalysisOutcome* outcome);
nlohmann::json AccuracySection(const AnalysisInput& in, const std::optional<TemperatureModel>& model,
                               const Output& out);
nlohmann::json DesignSection(const AnalysisInput& in, const AnalysisOptions& o, const Output& out);

}  // namespace starcal::analysis::internal
