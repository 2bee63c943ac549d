"""Helpers for tests that run the CLI or the executor in a child process."""

import signal


def default_sigint():
    """``preexec_fn``: Ctrl-C in the child as on a terminal. A shell's background job
    (``cmd &``) starts with SIGINT ignored, which Python then keeps ignoring (no
    KeyboardInterrupt at all)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
