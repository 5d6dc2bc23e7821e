#pragma once
// The two kinds of failure the command line distinguishes (INTERFACE.md): bad input exits 2 with
// one message naming the key, the value and what is allowed; a failure while running exits 1.
#include <stdexcept>
#include <string>

namespace shearcell {

/// Bad input: a config key, a command-line argument, an unreadable or foreign file. Exit status 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Something went wrong while running (I/O failure, numerical blow-up). Exit status 1.
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace shearcell
