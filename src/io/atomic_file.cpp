#include "src/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>

#include "src/core/errors.h"

namespace shearcell::io {
namespace {

[[noreturn]] void fail_with_errno(const std::string& what, const std::filesystem::path& path,
                                  int error_number) {
  throw RunError(what + " '" + path.string() + "': " + std::strerror(error_number));
}

// Closes a POSIX descriptor on every exit path; close errors on read-only descriptors carry no
// information worth reporting.
class FileDescriptor {
 public:
  explicit FileDescriptor(int descriptor) : descriptor_(descriptor) {}
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() {
    if (descriptor_ >= 0) ::close(descriptor_);
  }
  int get() const { return descriptor_; }
  // Closes now so that a failing close (data not written) can be reported.
  int close_now() {
    const int result = ::close(descriptor_);
    descriptor_ = -1;
    return result;
  }

 private:
  int descriptor_;
};

int open_retrying(const std::filesystem::path& path, int flags, mode_t mode = 0) {
  int descriptor;
  do {
    descriptor = ::open(path.c_str(), flags | O_CLOEXEC, mode);
  } while (descriptor < 0 && errno == EINTR);
  return descriptor;
}

std::filesystem::path directory_of(const std::filesystem::path& file) {
  const std::filesystem::path parent = file.parent_path();
  return parent.empty() ? std::filesystem::path(".") : parent;
}

}  // namespace

std::filesystem::path temporary_path_for(const std::filesystem::path& target) {
  std::filesystem::path temporary = target;
  temporary += ".tmp";
  return temporary;
}

void fsync_file(const std::filesystem::path& file) {
  FileDescriptor descriptor(open_retrying(file, O_RDONLY));
  if (descriptor.get() < 0) fail_with_errno("cannot open for fsync", file, errno);
  if (::fsync(descriptor.get()) != 0) fail_with_errno("cannot fsync", file, errno);
}

void fsync_directory(const std::filesystem::path& directory) {
  FileDescriptor descriptor(open_retrying(directory, O_RDONLY | O_DIRECTORY));
  if (descriptor.get() < 0) fail_with_errno("cannot open directory for fsync", directory, errno);
  // Some filesystems refuse fsync on directories (EINVAL); their renames are then as durable as
  // they get, which is not a reason to fail the run.
  if (::fsync(descriptor.get()) != 0 && errno != EINVAL) {
    fail_with_errno("cannot fsync directory", directory, errno);
  }
}

void commit_replacement(const std::filesystem::path& temporary,
                        const std::filesystem::path& target) {
  try {
    fsync_file(temporary);
    if (std::rename(temporary.c_str(), target.c_str()) != 0) {
      fail_with_errno("cannot rename '" + temporary.string() + "' over", target, errno);
    }
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
  fsync_directory(directory_of(target));
}

void write_text_atomically(const std::filesystem::path& target, std::string_view text) {
  const std::filesystem::path temporary = temporary_path_for(target);
  {
    FileDescriptor descriptor(open_retrying(temporary, O_WRONLY | O_CREAT | O_TRUNC, 0644));
    if (descriptor.get() < 0) fail_with_errno("cannot create", temporary, errno);
    const char* next = text.data();
    std::size_t remaining = text.size();
    while (remaining > 0) {
      const ssize_t written = ::write(descriptor.get(), next, remaining);
      if (written < 0) {
        if (errno == EINTR) continue;
        const int error_number = errno;
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
        fail_with_errno("cannot write", temporary, error_number);
      }
      next += written;
      remaining -= static_cast<std::size_t>(written);
    }
    if (descriptor.close_now() != 0) {
      const int error_number = errno;
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      fail_with_errno("cannot close", temporary, error_number);
    }
  }
  commit_replacement(temporary, target);
}

}  // namespace shearcell::io
