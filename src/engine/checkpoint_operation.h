#pragma once
// checkpoint.h5, written every `output.checkpoint_minutes` wall-clock minutes (checked where the
// driver checks the wall clock), when the run stops early and at the end; and loaded on --resume,
// after the checkpointed config is found to be the same scene (kResumeFreeKeys and, before the
// measured window, kResumeBeforeWindowKeys may change; after its start kResumeLengthenKey may
// grow, as the run driver allows).
// What goes into it is each operation's visit(archive) (state_archive.h); this one adds the config.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "src/engine/state_archive.h"
#include "src/engine/trigger.h"
#include "src/io/checkpoint_file.h"

namespace shearcell {

/// Keys a resumed run may change at any point: how it runs, not what it computes.
inline const std::vector<std::string_view> kResumeFreeKeys = {"run.threads",
                                                              "output.checkpoint_minutes"};
/// Keys a resumed run may also change while its measured window has not begun (the window's
/// blocks, MSD lags and snapshot strains are laid out from them when it opens). Once it has
/// begun, run.measure_strain may still grow (kResumeLengthenKey: the run driver checks how).
inline const std::vector<std::string_view> kResumeBeforeWindowKeys = {"run.measure_strain",
                                                                      "run.steady_strain_max"};
inline constexpr std::string_view kResumeLengthenKey = "run.measure_strain";

/// What a resumed config changes beside kResumeFreeKeys, for the run driver to judge against
/// the checkpointed phase.
struct ResumeChanges {
  /// The first change of a kResumeBeforeWindowKeys key other than kResumeLengthenKey (named,
  /// with both values).
  std::optional<std::string> before_window_change;
  /// run.measure_strain in the checkpoint, and whether the given config changes it.
  double checkpointed_measure_strain = 0;
  bool measure_strain_changed = false;
};

/// The first key (in the schema's order) whose value differs between two config texts, both
/// parsed with the config loader, the keys `ignored` aside; nullopt when they are the same scene.
/// The text names the key and both values. Throws InputError when either text does not parse.
std::optional<std::string> first_config_difference(const std::string& checkpointed,
                                                   const std::string& given,
                                                   const std::vector<std::string_view>& ignored = {
                                                       "run.threads"});

class CheckpointOperation {
 public:
  CheckpointOperation(std::filesystem::path path, std::string config_text,
                      double checkpoint_minutes)
      : path_(std::move(path)),
        config_text_(std::move(config_text)),
        trigger_(Trigger::every_minutes(checkpoint_minutes)) {}

  /// True when a checkpoint is due (the wall clock since the last one).
  bool due(const Moment& now) const { return trigger_.due(now); }
  /// The next checkpoint is one interval after `now` (the process started, or one was written).
  void mark(const Moment& now) { trigger_.mark(now); }
  /// Writes checkpoint.h5 atomically from `visit_all` (this operation's visit included).
  void write(const std::function<void(SavingArchive&)>& visit_all);
  /// Reads checkpoint.h5, checks that it is this scene's (only kResumeFreeKeys and
  /// kResumeBeforeWindowKeys may differ), and loads it through `visit_all`, which is told what
  /// changes (to refuse what the checkpointed phase does not allow).
  void load(const std::function<void(LoadingArchive&, const ResumeChanges&)>& visit_all);

  const Trigger& trigger() const { return trigger_; }
  const std::string& config_text() const { return config_text_; }
  const std::filesystem::path& path() const { return path_; }

  template <class A>
  void visit(A& a) {
    std::string text = config_text_;
    a.text("config", text);  // loading: already compared with ours in load()
  }

 private:
  std::filesystem::path path_;
  std::string config_text_;
  Trigger trigger_;
};

}  // namespace shearcell
