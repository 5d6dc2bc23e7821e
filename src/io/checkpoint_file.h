#pragma once
// checkpoint.h5: a store of named arrays that the engine fills with everything needed to continue
// a run bit for bit. The file layer knows nothing of their meaning; it guarantees that what is read
// back is exactly what was written, or refuses the file with a message saying why.
//
// On disk (HDF5):
//   /  @format = "shearcell-checkpoint", @format_version = 1,
//      @checksum_fnv1a64 = 16 hex digits over every stored name and value (see checkpoint_file.cpp)
//   /reals/<name>     float64 (n,)
//   /integers/<name>  int64 (n,)
//   /texts/<name>     uint8 (n,): the text's bytes, so any content round-trips exactly
// Names may contain '/' (nested groups) but no empty, "." or ".." components.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace shearcell::io {

inline constexpr char kCheckpointFormat[] = "shearcell-checkpoint";
inline constexpr std::int64_t kCheckpointFormatVersion = 1;

struct CheckpointData {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<std::int64_t>> integers;
  std::map<std::string, std::string> texts;

  bool operator==(const CheckpointData&) const = default;
};

/// Writes `<path>.tmp`, flushes and fsyncs it, renames it over `path` and fsyncs the directory: an
/// interrupted write leaves the previous checkpoint intact. Throws RunError (and removes the
/// temporary) on failure.
void write_checkpoint_atomically(const std::filesystem::path& path, const CheckpointData& data);

/// Reads and verifies a checkpoint. Throws InputError naming the file: missing, "not a checkpoint
/// (not an HDF5 file)", "not a checkpoint (foreign file ...)", an unsupported format version, or
/// "corrupted checkpoint (...)" when it is truncated, unreadable or fails its checksum.
CheckpointData read_checkpoint(const std::filesystem::path& path);

/// True when `path` is an HDF5 file carrying the checkpoint format attribute. Never throws.
bool is_checkpoint_file(const std::filesystem::path& path) noexcept;

/// The checksum stored in a checkpoint of `data` (64-bit FNV-1a, 16 lowercase hex digits).
std::string checkpoint_checksum(const CheckpointData& data);

}  // namespace shearcell::io
