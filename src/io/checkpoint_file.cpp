#include "src/io/checkpoint_file.h"

#include <hdf5.h>

#include <array>
#include <bit>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string_view>
#include <system_error>

#include "src/core/errors.h"
#include "src/io/atomic_file.h"
#include "src/io/hdf5.h"

namespace shearcell::io {
namespace {

constexpr std::string_view kFormatAttribute = "format";
constexpr std::string_view kFormatVersionAttribute = "format_version";
constexpr std::string_view kChecksumAttribute = "checksum_fnv1a64";
constexpr std::string_view kRealsGroup = "reals";
constexpr std::string_view kIntegersGroup = "integers";
constexpr std::string_view kTextsGroup = "texts";

// 64-bit FNV-1a. Fed with a fixed, platform-independent byte sequence (little-endian integers and
// IEEE bit patterns), so the same data hashes the same on every machine.
class Fnv1a64 {
 public:
  void bytes(const void* data, std::size_t size) {
    const auto* byte = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      state_ = (state_ ^ byte[i]) * 0x100000001b3ULL;
    }
  }
  void u64(std::uint64_t value) {
    for (int shift = 0; shift < 64; shift += 8) {
      const auto byte = static_cast<unsigned char>(value >> shift);
      bytes(&byte, 1);
    }
  }
  // The length first, so that ("ab", "c") and ("a", "bc") hash differently.
  void text(std::string_view value) {
    u64(value.size());
    bytes(value.data(), value.size());
  }
  std::uint64_t digest() const { return state_; }

 private:
  std::uint64_t state_ = 0xcbf29ce484222325ULL;
};

// The envelope: the file's first kEnvelopeBytes are an HDF5 user block, which HDF5 reserves and
// never parses. It holds kEnvelopeSignature, the length of the HDF5 part after it and that part's
// FNV-1a hash, so a truncated or damaged file is refused before libhdf5 reads a byte of it (libhdf5
// does not survive every damaged file: a flipped byte in a link heap frees an invalid pointer).
constexpr std::size_t kEnvelopeBytes = 512;  // the smallest user block HDF5 allows
constexpr std::string_view kEnvelopeSignature = "shearcell checkpoint envelope 1\n";

std::string hex(std::uint64_t value);

std::string envelope_text(std::uint64_t hdf5_bytes, std::uint64_t digest) {
  std::string text = std::string(kEnvelopeSignature) + "bytes " + std::to_string(hdf5_bytes) +
                     "\nfnv1a64 " + hex(digest) + "\n";
  text.resize(kEnvelopeBytes, '\0');
  return text;
}

std::string read_file_bytes(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

/// Fills in the envelope of a closed checkpoint file written with its user block.
void seal_envelope(const std::filesystem::path& path) {
  const std::string bytes = read_file_bytes(path);
  if (bytes.size() < kEnvelopeBytes) throw RunError("'" + path.string() + "': no user block");
  Fnv1a64 hash;
  hash.bytes(bytes.data() + kEnvelopeBytes, bytes.size() - kEnvelopeBytes);
  std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
  file.write(envelope_text(bytes.size() - kEnvelopeBytes, hash.digest()).data(), kEnvelopeBytes);
  file.flush();
  if (!file) throw RunError("cannot write the envelope of '" + path.string() + "'");
}

/// Refuses a file whose envelope does not match its bytes; files without an envelope (written
/// before it existed) pass on to the content checksum.
void verify_envelope(const std::filesystem::path& path) {
  const std::string bytes = read_file_bytes(path);
  if (bytes.compare(0, kEnvelopeSignature.size(), kEnvelopeSignature) != 0) return;
  const auto corrupted = [&](const std::string& why) {
    throw InputError("'" + path.string() + "' is a corrupted checkpoint (" + why + ")");
  };
  if (bytes.size() < kEnvelopeBytes) corrupted("truncated inside its envelope");
  const std::string envelope = bytes.substr(0, kEnvelopeBytes);
  unsigned long long length = 0;
  char digest[17] = {};
  if (std::sscanf(envelope.c_str() + kEnvelopeSignature.size(), "bytes %llu\nfnv1a64 %16s", &length,
                  digest) != 2)
    corrupted("unreadable envelope");
  if (length != bytes.size() - kEnvelopeBytes)
    corrupted(std::string(length > bytes.size() - kEnvelopeBytes ? "truncated" : "grown") + ": " +
              std::to_string(bytes.size() - kEnvelopeBytes) +
              " bytes after the envelope, which "
              "records " +
              std::to_string(length));
  Fnv1a64 hash;
  hash.bytes(bytes.data() + kEnvelopeBytes, bytes.size() - kEnvelopeBytes);
  if (hex(hash.digest()) != digest)
    corrupted("file checksum mismatch: stored " + std::string(digest) + ", bytes hash to " +
              hex(hash.digest()));
}

std::string hex(std::uint64_t value) {
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(value));
  return buffer;
}

void check_names(const std::filesystem::path& path, std::string_view section, const auto& arrays) {
  for (const auto& entry : arrays) {
    if (!h5::is_plain_relative_path(entry.first)) {
      throw RunError("cannot write checkpoint '" + path.string() + "': invalid " +
                     std::string(section) + " name '" + entry.first + "'");
    }
  }
}

void write_contents(const h5::File& file, const CheckpointData& data) {
  h5::write_attribute(file, kFormatAttribute, std::string_view(kCheckpointFormat));
  h5::write_attribute(file, kFormatVersionAttribute, kCheckpointFormatVersion);
  const h5::Group reals = h5::require_group(file, kRealsGroup);
  for (const auto& [name, values] : data.reals) {
    const std::array<hsize_t, 1> shape = {values.size()};
    h5::write_dataset<double>(reals, name, values, shape);
  }
  const h5::Group integers = h5::require_group(file, kIntegersGroup);
  for (const auto& [name, values] : data.integers) {
    const std::array<hsize_t, 1> shape = {values.size()};
    h5::write_dataset<std::int64_t>(integers, name, values, shape);
  }
  const h5::Group texts = h5::require_group(file, kTextsGroup);
  for (const auto& [name, text] : data.texts) {
    const std::array<hsize_t, 1> shape = {text.size()};
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(text.data());
    h5::write_dataset<std::uint8_t>(texts, name, std::span(bytes, text.size()), shape);
  }
  h5::write_attribute(file, kChecksumAttribute, std::string_view(checkpoint_checksum(data)));
}

[[noreturn]] void refuse_corrupted(const std::filesystem::path& path, const std::string& reason) {
  throw InputError("'" + path.string() + "' is a corrupted checkpoint (" + reason + ")");
}

[[noreturn]] void refuse_foreign(const std::filesystem::path& path, const std::string& reason) {
  throw InputError("'" + path.string() + "' is not a checkpoint (foreign file: " + reason + ")");
}

// Opens one section's datasets, insisting on the exact element type and rank written, so nothing
// is silently converted.
template <class T>
std::map<std::string, std::vector<T>> read_section(const h5::File& file, std::string_view section,
                                                   std::string_view expected_type) {
  std::map<std::string, std::vector<T>> arrays;
  if (!h5::is_group(file, section)) {
    throw RunError("the /" + std::string(section) + " group is missing");
  }
  const h5::Group group = h5::open_group(file, section);
  for (const std::string& name : h5::dataset_paths_below(group)) {
    const h5::Dataset dataset = h5::open_dataset(group, name);
    const std::string type = h5::type_description(dataset);
    const std::vector<hsize_t> shape = h5::shape_of(dataset);
    if (type != expected_type || shape.size() != 1) {
      // An error path: the temporaries cost nothing that matters.
      // NOLINTNEXTLINE(performance-inefficient-string-concatenation)
      throw RunError("/" + std::string(section) + "/" + name + " is " + type + " of rank " +
                     std::to_string(shape.size()) + ", expected one-dimensional " +
                     std::string(expected_type));
    }
    arrays.emplace(name, h5::read_all<T>(dataset));
  }
  return arrays;
}

}  // namespace

std::string checkpoint_checksum(const CheckpointData& data) {
  Fnv1a64 hash;
  hash.text(kCheckpointFormat);
  hash.text(kRealsGroup);
  hash.u64(data.reals.size());
  for (const auto& [name, values] : data.reals) {
    hash.text(name);
    hash.u64(values.size());
    for (double value : values) hash.u64(std::bit_cast<std::uint64_t>(value));
  }
  hash.text(kIntegersGroup);
  hash.u64(data.integers.size());
  for (const auto& [name, values] : data.integers) {
    hash.text(name);
    hash.u64(values.size());
    for (std::int64_t value : values) hash.u64(static_cast<std::uint64_t>(value));
  }
  hash.text(kTextsGroup);
  hash.u64(data.texts.size());
  for (const auto& [name, text] : data.texts) {
    hash.text(name);
    hash.text(text);
  }
  return hex(hash.digest());
}

void write_checkpoint_atomically(const std::filesystem::path& path, const CheckpointData& data) {
  check_names(path, "real", data.reals);
  check_names(path, "integer", data.integers);
  check_names(path, "text", data.texts);
  const std::filesystem::path temporary = temporary_path_for(path);
  try {
    {
      const hid_t creation = H5Pcreate(H5P_FILE_CREATE);
      if (creation < 0 || H5Pset_userblock(creation, kEnvelopeBytes) < 0)
        throw RunError("cannot set the user block of '" + temporary.string() + "'");
      const hid_t id = H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, creation, H5P_DEFAULT);
      H5Pclose(creation);
      if (id < 0) throw RunError("cannot create '" + temporary.string() + "'");
      h5::File file(id);
      write_contents(file, data);
      h5::flush(file);
      file.close();
    }
    seal_envelope(temporary);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
  commit_replacement(temporary, path);
}

CheckpointData read_checkpoint(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    throw InputError("cannot read checkpoint '" + path.string() + "': no such file");
  }
  if (std::filesystem::is_directory(path, error)) {
    throw InputError("cannot read checkpoint '" + path.string() + "': it is a directory");
  }
  verify_envelope(path);
  if (!h5::is_hdf5_file(path)) {
    throw InputError("'" + path.string() + "' is not a checkpoint (not an HDF5 file)");
  }
  h5::File file;
  try {
    file = h5::open_file(path, h5::Access::kReadOnly);
  } catch (const InputError& open_error) {
    // open_file's message starts with the path, which refuse_corrupted already names.
    std::string reason = open_error.what();
    const std::string named = "'" + path.string() + "' is ";
    if (reason.starts_with(named)) reason.erase(0, named.size());
    refuse_corrupted(path, reason);
  }

  try {
    if (!h5::has_attribute(file, kFormatAttribute)) {
      refuse_foreign(path, "no '" + std::string(kFormatAttribute) + "' attribute");
    }
    const std::string format = h5::read_string_attribute(file, kFormatAttribute);
    if (format != kCheckpointFormat) {
      refuse_foreign(path, "format is '" + format + "', not '" + kCheckpointFormat + "'");
    }
    if (!h5::has_attribute(file, kFormatVersionAttribute)) {
      refuse_corrupted(path, "no '" + std::string(kFormatVersionAttribute) + "' attribute");
    }
    const std::int64_t version = h5::read_int64_attribute(file, kFormatVersionAttribute);
    if (version != kCheckpointFormatVersion) {
      throw InputError("'" + path.string() + "' is a checkpoint of format version " +
                       std::to_string(version) + "; this shearcell reads version " +
                       std::to_string(kCheckpointFormatVersion));
    }
    if (!h5::has_attribute(file, kChecksumAttribute)) {
      refuse_corrupted(path, "no stored checksum");
    }
    const std::string stored_checksum = h5::read_string_attribute(file, kChecksumAttribute);

    CheckpointData data;
    data.reals = read_section<double>(file, kRealsGroup, "float64");
    data.integers = read_section<std::int64_t>(file, kIntegersGroup, "int64");
    for (auto& [name, bytes] : read_section<std::uint8_t>(file, kTextsGroup, "uint8")) {
      data.texts.emplace(name, std::string(bytes.begin(), bytes.end()));
    }
    const std::string computed_checksum = checkpoint_checksum(data);
    if (computed_checksum != stored_checksum) {
      refuse_corrupted(path, "checksum mismatch: stored " + stored_checksum +
                                 ", contents hash to " + computed_checksum);
    }
    return data;
  } catch (const RunError& read_error) {
    refuse_corrupted(path, read_error.what());
  }
}

bool is_checkpoint_file(const std::filesystem::path& path) noexcept {
  try {
    if (!h5::is_hdf5_file(path)) return false;
    const h5::File file = h5::open_file(path, h5::Access::kReadOnly);
    return h5::has_attribute(file, kFormatAttribute) &&
           h5::read_string_attribute(file, kFormatAttribute) == kCheckpointFormat;
  } catch (...) {
    return false;
  }
}

}  // namespace shearcell::io
