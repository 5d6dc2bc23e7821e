#pragma once
// SIGINT and SIGTERM ask a running scene to write a checkpoint and stop; the driver polls for the
// request between steps (an async-signal-safe atomic store is all the handler does).

namespace shearcell {

/// Installs the SIGINT/SIGTERM handlers.
void install_stop_handlers();

/// The signal that asked the run to stop, 0 while none has.
int requested_stop_signal();

}  // namespace shearcell
