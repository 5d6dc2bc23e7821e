#pragma once
// TOML text (and --set overrides) to a validated SceneConfig, and back. The keys, their defaults,
// ranges and descriptions are the table in config_schema.cpp; INTERFACE.md documents them.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "src/config/scene_config.h"

namespace shearcell {

/// Parses TOML text (source_name is used in messages), applies overrides "section.key=value" (the
/// value parsed as a TOML value; if that fails, taken as a bare string, e.g.
/// run.steady_strain=auto), validates, fills defaults. Every problem throws InputError with one
/// line naming the key, the value and what is allowed.
SceneConfig parse_config(std::string_view toml_text, std::string_view source_name,
                         const std::vector<std::string>& overrides = {});

/// parse_config() on the contents of a file; an unreadable file is an InputError too.
SceneConfig load_config(const std::filesystem::path& path,
                        const std::vector<std::string>& overrides = {});

/// The fully resolved config as TOML: every key, defaults included, each after a comment line
/// describing it; absent optionals are left out (as comments) or written as their "auto" form.
/// parse_config(to_toml(c)) gives back c exactly, doubles bit for bit.
std::string to_toml(const SceneConfig& config);

}  // namespace shearcell
