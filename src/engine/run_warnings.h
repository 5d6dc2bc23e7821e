#pragma once
// What a finished run says about itself beyond its numbers: the warnings that flag a run whose
// results should not be taken at face value (INTERFACE.md, "Warnings"), and the short result block
// printed on stderr at the end. Both read only the summary and the config, so a test can feed them
// a summary by hand.
#include <filesystem>
#include <string>
#include <vector>

#include "src/config/scene_config.h"
#include "src/io/summary_json.h"

namespace shearcell {

/// How far a mean may sit from its target before it is flagged: beyond this many standard errors
/// plus this relative tolerance (the 72 runs of the paper's sweep all lie within 3 %).
struct TargetTolerance {
  double standard_errors = 3.0;
  double relative = 0.05;
};

/// One sentence per problem, each naming what went wrong, the figure that shows it and what to
/// change. Empty for a sound run.
std::vector<std::string> run_warnings(const io::SummaryJson& summary, const SceneConfig& config,
                                      TargetTolerance tolerance = {});

/// The result block of the end of a run: the main figures with their errors and the directory.
std::string result_block(const io::SummaryJson& summary, const std::filesystem::path& out_dir);

}  // namespace shearcell
