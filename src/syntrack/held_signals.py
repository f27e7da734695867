"""SIGINT and SIGTERM held over a step that must happen whole, and raised after it."""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager


@contextmanager
def signals_held():
    """Hold SIGINT and SIGTERM for a few steps that must happen all or not at all (renames, a
    message and its reply).

    Their Python handlers are swapped for one that notes the signal, and the first noted one
    is passed to its own handler on leaving. (Blocking them with pthread_sigmask holds them in
    this thread only: the kernel then hands a Ctrl-C to another thread, numba's workers, and
    Python runs the handler in the main thread all the same, between two renames.) Outside
    the main thread, where no signal handler runs, nothing is held. Yields the list of the
    signals noted so far (a step that may block can look at it and give up).
    """
    noted: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield noted
        return
    previous = {s: signal.signal(s, lambda signum, frame: noted.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield noted
    finally:
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        for s in noted[:1]:
            handler = previous[s]
            if callable(handler):
                handler(s, None)  # default_int_handler raises KeyboardInterrupt, and so on
            elif handler != signal.SIG_IGN:
                signal.raise_signal(s)  # the default action
