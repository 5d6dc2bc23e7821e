#pragma once
// Replacing a file so that a crash at any instant leaves either the old or the new version, never a
// mix: write a sibling temporary, fsync it, rename it over the target (atomic within one
// directory), then fsync the directory so the rename itself survives a power cut.
#include <filesystem>
#include <string_view>

namespace shearcell::io {

/// `<target>.tmp` next to the target: rename(2) is atomic only within one filesystem.
std::filesystem::path temporary_path_for(const std::filesystem::path& target);

/// Flushes a file's data and metadata to stable storage. Throws RunError.
void fsync_file(const std::filesystem::path& file);

/// Flushes a directory's entries (e.g. a completed rename) to stable storage. Throws RunError.
void fsync_directory(const std::filesystem::path& directory);

/// fsyncs the finished `temporary`, renames it over `target` and fsyncs the directory. On failure
/// the temporary is removed, the previous target stays intact, and RunError is thrown.
void commit_replacement(const std::filesystem::path& temporary,
                        const std::filesystem::path& target);

/// Writes `text` to `target` atomically (through temporary_path_for(target)). Throws RunError.
void write_text_atomically(const std::filesystem::path& target, std::string_view text);

}  // namespace shearcell::io
