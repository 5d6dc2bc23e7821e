#include "src/engine/checkpoint_operation.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <stdexcept>
#include <variant>

#include "src/config/config_loader.h"
#include "src/config/config_schema.h"
#include "src/core/errors.h"

namespace shearcell {
namespace {

std::string value_text(double v) {
  return config_schema::format_real(v, false);
}
std::string value_text(std::int64_t v) {
  return std::to_string(v);
}
std::string value_text(bool v) {
  return v ? "true" : "false";
}
std::string value_text(const std::string& v) {
  return config_schema::quote_string(v);
}
template <class T>
std::string value_text(const std::optional<T>& v) {
  return v ? value_text(*v) : std::string("absent");
}

bool same(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
template <class T>
bool same(const T& a, const T& b) {
  return a == b;
}
template <class T>
bool same(const std::optional<T>& a, const std::optional<T>& b) {
  return a.has_value() == b.has_value() && (!a || same(*a, *b));
}

SceneConfig parse(const std::string& text, const char* what) {
  try {
    return parse_config(text, what);
  } catch (const InputError& e) {
    throw InputError(std::string("--resume: ") + what + " does not parse (" + e.what() + ")");
  }
}

std::string joined(const std::vector<std::string_view>& names) {
  std::string out;
  for (std::size_t k = 0; k < names.size(); ++k)
    out += (k == 0 ? "" : k + 1 == names.size() ? " and " : ", ") + std::string(names[k]);
  return out;
}

}  // namespace

std::optional<std::string> first_config_difference(const std::string& checkpointed,
                                                   const std::string& given,
                                                   const std::vector<std::string_view>& ignored) {
  SceneConfig a = parse(checkpointed, "the checkpointed config");
  SceneConfig b = parse(given, "the config");
  for (const config_schema::KeySpec& key : config_schema::keys()) {
    if (std::find(ignored.begin(), ignored.end(), key.name) != ignored.end()) continue;
    // With a grain count the height is not used (and config.toml records none).
    if (key.name == "cell.height" && a.grains.count && b.grains.count) continue;
    std::optional<std::string> difference;
    std::visit(
        [&](auto access) {
          const auto& va = access(a);
          const auto& vb = access(b);
          if (!same(va, vb))
            difference = std::string(key.name) + " (checkpoint has " + value_text(va) +
                         ", the config gives " + value_text(vb) + ")";
        },
        key.field);
    if (difference) return difference;
  }
  return std::nullopt;
}

void CheckpointOperation::write(const std::function<void(SavingArchive&)>& visit_all) {
  io::CheckpointData data;
  SavingArchive a(data);
  visit_all(a);
  write_checkpoint_atomically(path_, data);
}

void CheckpointOperation::load(
    const std::function<void(LoadingArchive&, const ResumeChanges&)>& visit_all) {
  const io::CheckpointData data = io::read_checkpoint(path_);
  const auto it = data.texts.find("config");
  if (it == data.texts.end())
    throw InputError(path_.string() + ": not a shearcell run checkpoint (no config)");
  // The checkpointed run must be the same scene; kResumeFreeKeys and kResumeBeforeWindowKeys
  // aside.
  std::vector<std::string_view> changeable = kResumeFreeKeys;
  changeable.insert(changeable.end(), kResumeBeforeWindowKeys.begin(),
                    kResumeBeforeWindowKeys.end());
  if (const auto difference = first_config_difference(it->second, config_text_, changeable))
    throw InputError("--resume: the config differs from the checkpointed run's in " + *difference +
                     "; on --resume only " + joined(changeable) + " may change");
  ResumeChanges changes;
  std::vector<std::string_view> free_and_length = kResumeFreeKeys;
  free_and_length.push_back(kResumeLengthenKey);
  changes.before_window_change = first_config_difference(it->second, config_text_, free_and_length);
  changes.checkpointed_measure_strain =
      parse(it->second, "the checkpointed config").run.measure_strain;
  changes.measure_strain_changed = !same(changes.checkpointed_measure_strain,
                                         parse(config_text_, "the config").run.measure_strain);
  LoadingArchive a(data, path_.string());
  try {
    visit_all(a, changes);
  } catch (const std::invalid_argument& e) {
    throw InputError(path_.string() + ": corrupted or foreign checkpoint (" + e.what() + ")");
  }
}

}  // namespace shearcell
