"""pytest configuration: hypothesis runs derandomized under CI, so that a red build is
reproducible; locally it explores new examples each run."""

import os
import signal

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

# The Ctrl-C tests send SIGINT to child interpreters. A test run started in the
# background of a non-interactive shell inherits SIGINT ignored, and an interpreter that
# starts with it ignored never raises KeyboardInterrupt: restore Python's handler here,
# so that children start with the default disposition.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
