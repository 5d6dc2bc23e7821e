#pragma once
// `shearcell analyze DIR`: the analyses of a finished (or running) run, computed from the frames
// saved in DIR/run.h5 by the same analysis code the run uses online.
#include <filesystem>
#include <string>
#include <vector>

namespace shearcell {

/// Returns the exit status; throws InputError for a directory that holds no run or no frames.
/// With `summary_path` set, the results go to that JSON file alone (a summary of the analysis
/// keys) and the run's summary.json and run.h5 stay as they are: other readings of the same frames.
int analyze_run(const std::filesystem::path& dir, const std::vector<std::string>& overrides,
                bool quiet, const std::filesystem::path& summary_path = {});

}  // namespace shearcell
