"""Ending a run cleanly on SIGINT (Ctrl-C) and SIGTERM (a batch system's time limit) instead of dying in a kernel.

:class:`SignalStop` turns the two signals, while it is active, into a request
that the work checks at a clean point: a :class:`~landlab_avalanche.io.Recorder`
run checks it after every sub-step (``interrupt=``) and ends with the reason
``"interrupted"``, its file complete. Work that has no such point (the members
of an ensemble) asks for :class:`Interrupted` to be raised at once instead.
A second signal always raises :class:`Interrupted` at once. SIGKILL cannot be
caught: what survives it is what was synced to disk (see the Recorder).
"""
import signal
import threading

#: The signals that ask a run to stop.
SIGNALS = (signal.SIGINT, signal.SIGTERM)


def exit_status(signum):
    """The exit status of a command ended by signal ``signum``, as a shell reports it: 128 + its number.

    Examples
    --------
    >>> import signal
    >>> from landlab_avalanche.interrupt import exit_status
    >>> exit_status(signal.SIGINT), exit_status(signal.SIGTERM)
    (130, 143)
    """
    return 128 + int(signum)


class Interrupted(BaseException):
    """A signal stopped work that could not wait for a clean point (a BaseException, like KeyboardInterrupt).

    Parameters
    ----------
    signum : int
        The signal's number.
    """

    def __init__(self, signum):
        self.signum = int(signum)
        self.name = signal.Signals(self.signum).name
        super().__init__(f"stopped by {self.name}")


class SignalStop:
    """While active (a ``with`` block), SIGINT and SIGTERM ask the work to stop instead of ending the process.

    Calling the object returns the name of the first signal received
    (``"SIGINT"``, ``"SIGTERM"``) or None: it is the ``interrupt`` callable of
    :meth:`Recorder.run <landlab_avalanche.io.Recorder.run>`. Handlers can only
    be installed in the main thread; elsewhere the object is inert (calling
    it returns None). On leaving the block the previous handlers come back.

    Parameters
    ----------
    raise_now : bool, optional
        Raise :class:`Interrupted` from the handler at the first signal
        (for work with no point at which it checks the request). Default
        False: only a second signal raises.

    Examples
    --------
    >>> import os, signal
    >>> from landlab_avalanche.interrupt import SignalStop
    >>> with SignalStop() as stop:
    ...     before = stop()
    ...     os.kill(os.getpid(), signal.SIGTERM)
    ...     after = stop()
    >>> before, after, stop.exit_status
    (None, 'SIGTERM', 143)
    """

    def __init__(self, raise_now=False):
        self._raise_now = bool(raise_now)
        self._previous = {}
        self.signum = None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for signum in SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc):
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}

    def _handle(self, signum, frame):
        first = self.signum is None
        if first:
            self.signum = signum
        if self._raise_now or not first:
            raise Interrupted(signum)

    def __call__(self):
        return None if self.signum is None else signal.Signals(self.signum).name

    @property
    def exit_status(self):
        """128 + the number of the signal received (None if none was)."""
        return None if self.signum is None else exit_status(self.signum)
