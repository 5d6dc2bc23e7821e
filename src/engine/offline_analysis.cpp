#include "src/engine/offline_analysis.h"

#include "src/core/errors.h"

namespace shearcell {

int analyze_run(const std::filesystem::path& dir, const std::vector<std::string>& overrides, bool quiet) {
  (void)overrides;
  (void)quiet;
  throw InputError("analyze " + dir.string() + ": not implemented yet");
}

}  // namespace shearcell
