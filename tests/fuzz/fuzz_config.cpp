// libFuzzer target: parse_config must return or throw InputError whatever the bytes; anything else
// escaping (another exception, a crash, a sanitizer report) is a bug. What parses must also write
// back through to_toml() to text that parses to the same config.
//
// Leading lines "--set SECTION.KEY=VALUE" of an input are taken as overrides, so the fuzzer
// explores those too; the rest is the TOML text.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "src/config/config_loader.h"
#include "src/core/errors.h"

namespace {

constexpr std::string_view kOverridePrefix = "--set ";

[[noreturn]] void report_bug(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_config: %s\n%s\n", what, detail.c_str());
  std::abort();
}

void check_round_trip(const shearcell::SceneConfig& config) {
  const std::string text = shearcell::to_toml(config);
  try {
    const std::string again = shearcell::to_toml(shearcell::parse_config(text, "to_toml"));
    if (again != text)
      report_bug("to_toml -> parse_config changed the config", text + "\n" + again);
  } catch (const shearcell::InputError& error) {
    report_bug(error.what(), text);  // to_toml wrote something parse_config refuses
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view input(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  while (input.substr(0, kOverridePrefix.size()) == kOverridePrefix) {
    const std::size_t line_end = input.find('\n');
    overrides.emplace_back(input.substr(kOverridePrefix.size(), line_end - kOverridePrefix.size()));
    input = line_end == std::string_view::npos ? std::string_view{} : input.substr(line_end + 1);
  }
  try {
    check_round_trip(shearcell::parse_config(input, "fuzz.toml", overrides));
  } catch (const shearcell::InputError&) {
    // The expected outcome for most inputs.
  }
  return 0;
}
