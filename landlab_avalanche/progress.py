"""Progress of a run over model time: a rich progress bar in a terminal, short plain lines elsewhere."""
import math
import sys
import time

import numpy as np

from ._validation import finite_positive


class Progress:
    """Progress of a run over model time, with its volume and kinetic energy, on a text stream.

    In a terminal the run is shown as a `rich <https://rich.readthedocs.io>`_
    progress bar over model time, with the model time, the wall time since
    the start, the volume in the domain and the kinetic energy. Where the
    stream is not a terminal (a log file, a pipe, a notebook's standard
    error), it receives one plain line whenever the model time has advanced
    by ``line_fraction`` of ``total`` or ``line_interval`` seconds of wall
    time have passed since the last line, whichever comes first, and a final
    line at :meth:`close`; the lines hold no control characters::

        model time 30.00 / 300.00 s, wall 4.2 s, volume 22035 m3, kinetic energy 1.204e+07 J

    The volume and the kinetic energy cost a pass over the grid: ``measure``
    is called only when a line or the bar is drawn (at most ten times a
    second in a terminal), not at every :meth:`update`.

    Parameters
    ----------
    total : float
        Model time the run lasts at most (s), finite and > 0.
    measure : callable
        Called with no arguments, returns (volume (m3), kinetic energy (J))
        of the flow now.
    start : float, optional
        Model time at the start (s): the bar runs from ``start`` to
        ``start + total``. Default 0.
    stream : text stream, optional
        Where to write; default ``sys.stderr`` (the one in place when the
        Progress is made).
    terminal : bool, optional
        Draw the rich bar (True) or write plain lines (False); default
        whether ``stream`` is a terminal (its ``isatty()``).
    line_fraction : float, optional
        Plain lines only: fraction (-) of ``total``, in (0, 1], of model
        time between two lines. Default 0.1.
    line_interval : float, optional
        Plain lines only: wall time (s), > 0, after which a line is written
        even if the model time has not advanced by ``line_fraction``.
        Default 30.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> bar = Progress(2.0, lambda: (150.0, 1.25e4), stream=out)  # a StringIO is no terminal
    >>> for k in range(1, 9):
    ...     bar.update(0.25 * k)
    >>> bar.close("stopped")
    >>> for line in out.getvalue().splitlines():
    ...     print(line.replace(line[line.index("wall"):line.index("volume")], "wall ..., "))
    model time 0.25 / 2.00 s, wall ..., volume 150 m3, kinetic energy 1.25e+04 J
    model time 0.50 / 2.00 s, wall ..., volume 150 m3, kinetic energy 1.25e+04 J
    model time 0.75 / 2.00 s, wall ..., volume 150 m3, kinetic energy 1.25e+04 J
    model time 1.00 / 2.00 s, wall ..., volume 150 m3, kinetic energy 1.25e+04 J
    model time 1.25 / 2.00 s, wall ..., volume 150 m3, kinetic energy 1.25e+04 J
    model time 1.50 / 2.00 s, wall ..., volume 150 m3, kinetic energy 1.25e+04 J
    model time 1.75 / 2.00 s, wall ..., volume 150 m3, kinetic energy 1.25e+04 J
    model time 2.00 / 2.00 s, wall ..., volume 150 m3, kinetic energy 1.25e+04 J, stopped

    (0.25 s is 12.5 % of the 2 s, so every update above passes a 10 % mark;
    the last is the final line of :meth:`close`.)
    """

    #: Shortest wall time between two redraws of the terminal bar (s).
    REFRESH = 0.1

    def __init__(self, total, measure, start=0.0, stream=None, terminal=None, line_fraction=0.1,
                 line_interval=30.0):
        self._total = finite_positive("total", total, "s")
        if not callable(measure):
            raise ValueError(f"measure: must be a callable returning (volume, kinetic energy) (got {measure!r})")
        self._measure = measure
        try:
            start = float(start)
        except (TypeError, ValueError):
            start = math.nan
        if not math.isfinite(start):
            raise ValueError(f"start: must be a finite model time (s) (got {start!r})")
        self._start = start
        self._end = start + self._total
        self._stream = sys.stderr if stream is None else stream
        if not callable(getattr(self._stream, "write", None)):
            raise ValueError(f"stream: must be a text stream with a write method (got {self._stream!r})")
        fraction = finite_positive("line_fraction", line_fraction, "(-)")
        if fraction > 1.0:
            raise ValueError(f"line_fraction: must be in (0, 1] (-) (got {line_fraction!r})")
        self._line_fraction = fraction
        self._line_interval = finite_positive("line_interval", line_interval, "s")
        self._terminal = is_terminal(self._stream) if terminal is None else bool(terminal)
        self._began = time.perf_counter()
        self._time = start
        self._closed = False
        self._last_shown = self._began  # wall clock of the last line or redraw
        self._next_mark = fraction  # the next fraction of total that earns a plain line
        self._bar = None
        if self._terminal:
            self._start_bar()

    @property
    def terminal(self):
        """Whether the progress is drawn as a rich bar (True) or written as plain lines (False)."""
        return self._terminal

    def update(self, model_time):
        """Tell the progress the model time now (s); it draws or writes if it is due."""
        if self._closed:
            return
        self._time = float(model_time)
        now = time.perf_counter()
        if self._terminal:
            if now - self._last_shown >= self.REFRESH:
                self._draw(now)
            return
        fraction = (self._time - self._start) / self._total
        passed_mark = fraction < 1.0 and fraction >= self._next_mark * (1.0 - 1e-12)
        if passed_mark or now - self._last_shown >= self._line_interval:
            self._write_line(now)
            self._next_mark = (math.floor(fraction / self._line_fraction * (1.0 + 1e-12)) + 1) * self._line_fraction

    def close(self, note=None):
        """Draw the final state (with ``note``, e.g. why the run ended, if given) and end the progress."""
        if self._closed:
            return
        self._closed = True
        now = time.perf_counter()
        if self._terminal:
            try:
                self._draw(now)
            finally:
                self._bar.stop()
            if note:
                self._bar.console.print(note, markup=False, highlight=False)
        else:
            self._write_line(now, note)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ----------------------------------------------------------------- drawing
    def _quantities(self, now):
        volume, energy = self._measure()
        return self._time, now - self._began, float(volume), float(energy)

    def _write_line(self, now, note=None):
        t, wall, volume, energy = self._quantities(now)
        line = (f"model time {t:.2f} / {self._end:.2f} s, wall {wall:.1f} s, volume {volume:.6g} m3, "
                f"kinetic energy {energy:.4g} J")
        if note:
            line += f", {note}"
        self._stream.write(line + "\n")
        self._stream.flush()
        self._last_shown = now

    def _start_bar(self):
        from rich.console import Console
        from rich.progress import BarColumn, Progress as RichProgress, TaskProgressColumn, TextColumn

        console = Console(file=self._stream, force_terminal=True)
        # no redirection of sys.stdout / sys.stderr, no refresh thread: the run redraws (update)
        self._bar = RichProgress(
            BarColumn(bar_width=12), TaskProgressColumn(), TextColumn("{task.fields[status]}", markup=False),
            console=console, auto_refresh=False, redirect_stdout=False, redirect_stderr=False,
        )
        self._task = self._bar.add_task("", total=self._total, status="")
        self._bar.start()
        self._draw(time.perf_counter())

    def _draw(self, now):
        t, wall, volume, energy = self._quantities(now)
        status = f"model {t:.2f}/{self._end:.2f} s  wall {wall:.1f} s  V {volume:.5g} m3  KE {energy:.3g} J"
        done = min(max(t - self._start, 0.0), self._total)
        self._bar.update(self._task, completed=done, status=status, refresh=True)
        self._last_shown = now


def progress_bar(progress, total, measure, start=0.0):
    """The :class:`Progress` that a ``progress`` argument asks for, or None.

    Parameters
    ----------
    progress : bool, text stream or Progress
        False or None: no progress (None is returned). True: a new Progress
        on ``sys.stderr``. A text stream (anything with ``write``): a new
        Progress on it (a rich bar if it is a terminal, plain lines if not).
        A Progress: that one, to carry on (its caller closes it).
    total : float
        Model time the run lasts at most (s), finite and > 0.
    measure : callable
        Returns (volume (m3), kinetic energy (J)); see :class:`Progress`.
    start : float, optional
        Model time at the start (s).

    Returns
    -------
    Progress or None

    Examples
    --------
    >>> import io
    >>> progress_bar(False, 10.0, lambda: (0.0, 0.0)) is None
    True
    >>> bar = progress_bar(io.StringIO(), 10.0, lambda: (0.0, 0.0))
    >>> bar.terminal, progress_bar(bar, 10.0, lambda: (0.0, 0.0)) is bar
    (False, True)
    """
    if progress is None:
        return None
    if isinstance(progress, Progress):
        return progress
    if isinstance(progress, (bool, np.bool_)):
        return Progress(total, measure, start=start) if progress else None
    if callable(getattr(progress, "write", None)):
        return Progress(total, measure, start=start, stream=progress)
    raise ValueError(f"progress: must be True, False or a text stream to write to (got {progress!r})")


def is_terminal(stream):
    """Whether ``stream`` is a terminal (False for a closed, detached or file-like stream without ``isatty``).

    Examples
    --------
    >>> import io
    >>> from landlab_avalanche.progress import is_terminal
    >>> is_terminal(io.StringIO())
    False
    """
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty()) if callable(isatty) else False
    except (OSError, ValueError):  # a closed or detached stream
        return False

