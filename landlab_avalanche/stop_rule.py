"""When a run ends: the one stop rule of ``run_until_stopped``, ``Recorder.run`` and the command line, and the loop it ends."""
import math

from ._validation import as_number, parse_number
from .progress import progress_bar

#: Why a run ended: every speed is exactly zero; the kinetic energy fell below
#: the chosen fraction of its peak; the longest duration was reached; a signal
#: (SIGINT, SIGTERM: :mod:`landlab_avalanche.interrupt`) asked it to stop.
STOP_REASONS = ("stopped", "kinetic_energy", "max_time", "interrupted")


def fraction(value, name="kinetic_energy_fraction"):
    """A kinetic-energy fraction in [0, 1) (-) as a float, else a ValueError naming the parameter.

    The value must be a number (a string is refused: see :mod:`landlab_avalanche._validation`).

    Examples
    --------
    >>> from landlab_avalanche.stop_rule import fraction
    >>> fraction(0.01)
    0.01
    >>> fraction("0.01")
    Traceback (most recent call last):
    ...
    ValueError: kinetic_energy_fraction: must be a number (-), got the string '0.01'
    """
    value = as_number(name, value, "(-)")
    if not (math.isfinite(value) and 0.0 <= value < 1.0):
        raise ValueError(
            f"{name}: must lie in [0, 1) (-), the fraction of the peak kinetic energy below which "
            f"the flow counts as stopped, 0 for a true stop (got {value})"
        )
    return value


def check_fraction(value, name="kinetic_energy_fraction"):
    """:func:`fraction` that also takes text, for the command line (``cli.py``); the Python API uses :func:`fraction`."""
    return fraction(parse_number(name, value, "(-)"), name=name)


class StopRule:
    """The criteria that end a run before its longest duration.

    A run ends with reason ``"stopped"`` once every velocity is exactly zero,
    with ``"kinetic_energy"`` once the kinetic energy has fallen below
    ``kinetic_energy_fraction`` times its peak (the largest value seen since
    the rule began, the start of the run included; AvaFrame's ``stopCrit``),
    with ``"interrupted"`` once ``interrupt`` says so (a signal asked the run
    to stop), and with ``"max_time"`` if none happened in time.  The rule is tested
    after every sub-step; its peak lasts as long as the rule, so a run made of
    several calls (a recording) keeps one peak.

    Parameters
    ----------
    kinetic_energy_fraction : float, optional
        Fraction (-) in [0, 1) of the peak kinetic energy; 0 (default) waits
        for a true stop.
    interrupt : callable, optional
        Called after every sub-step; a true value (e.g. the name of a signal,
        :class:`~landlab_avalanche.interrupt.SignalStop`) ends the run with
        the reason ``"interrupted"``.

    Examples
    --------
    >>> from landlab_avalanche.stop_rule import StopRule
    >>> rule = StopRule(kinetic_energy_fraction=0.01)
    >>> rule.begin(0.0)  # released at rest
    >>> [rule.reason(True, lambda: ke) for ke in (50.0, 200.0, 30.0, 1.9)]
    [None, None, None, 'kinetic_energy']
    >>> rule.peak_kinetic_energy
    200.0
    >>> StopRule().reason(False, None)  # no velocity left anywhere
    'stopped'
    """

    def __init__(self, kinetic_energy_fraction=0.0, interrupt=None):
        self._fraction = fraction(kinetic_energy_fraction)
        if interrupt is not None and not callable(interrupt):
            raise ValueError(f"interrupt: must be a callable (e.g. a SignalStop) or None, got {interrupt!r}")
        self._interrupt = interrupt
        self._peak = None
        self._begun = False

    @property
    def kinetic_energy_fraction(self):
        """Fraction (-) of the peak kinetic energy below which the flow counts as stopped (0: true stop only)."""
        return self._fraction

    @property
    def peak_kinetic_energy(self):
        """The largest kinetic energy seen since :meth:`begin` (J); None before, or if the fraction is 0."""
        return self._peak

    @property
    def begun(self):
        """Whether :meth:`begin` has been called."""
        return self._begun

    def begin(self, kinetic_energy):
        """Start the rule with the kinetic energy at the start of the run (J; a callable or a number)."""
        self._begun = True
        if self._fraction > 0.0:
            self._peak = float(kinetic_energy() if callable(kinetic_energy) else kinetic_energy)

    def reason(self, moving, kinetic_energy):
        """Why the run ends after this sub-step, or None if it goes on.

        Parameters
        ----------
        moving : bool
            Whether any velocity is nonzero.
        kinetic_energy : callable
            Returns the kinetic energy now (J); called only when the fraction is > 0.

        Returns
        -------
        {"stopped", "kinetic_energy", "interrupted", None}
        """
        if not moving:
            return "stopped"
        if self._fraction > 0.0:
            ke = float(kinetic_energy())
            self._peak = ke if self._peak is None else max(self._peak, ke)
            if ke < self._fraction * self._peak:
                return "kinetic_energy"
        if self._interrupt is not None and self._interrupt():  # a run that has ended anyway says why
            return "interrupted"
        return None


def run_for(duration, substep, moving, kinetic_energy, rule=None, progress=False, measure=None, start=0.0):
    """Take sub-steps for ``duration`` seconds, or until ``rule`` ends the run: the loop of a run.

    :meth:`~landlab_avalanche.AvalancheFlow.run_until` and
    :meth:`~landlab_avalanche.AvalancheFlow.run_until_stopped` run it with
    the component's sub-step.  The rule (begun here with the kinetic energy
    now, unless it has begun already) is asked after every sub-step; the
    last sub-step is cut to end the run at ``duration`` exactly.

    Parameters
    ----------
    duration : float
        Longest duration to run (s), > 0.
    substep : callable
        ``substep(max_dt)`` takes one sub-step of at most ``max_dt`` seconds
        and returns the step taken (s).
    moving : callable
        ``moving()`` is True while any velocity is nonzero.
    kinetic_energy : callable
        ``kinetic_energy()`` is the kinetic energy now (J); asked only by a
        rule with a fraction > 0.
    rule : StopRule, optional
        What ends the run early; None: only ``duration`` does.
    progress : bool, text stream or Progress, optional
        As :func:`~landlab_avalanche.progress.progress_bar` takes it; a
        :class:`~landlab_avalanche.progress.Progress` given is updated but
        left open (its owner closes it), one made here is closed with the
        reason the run ended.
    measure : callable, optional
        ``measure()`` is (volume, kinetic energy) for the progress display.
    start : float, optional
        Model time at the start of the run (s), for the progress display.

    Returns
    -------
    run : float
        The duration run (s): ``duration`` unless the rule ended the run.
    reason : str
        Why the run ended, one of :data:`STOP_REASONS`.

    Examples
    --------
    A flow that stops moving after 0.7 s, in sub-steps of 0.25 s:

    >>> from landlab_avalanche.stop_rule import StopRule, run_for
    >>> clock = [0.0]
    >>> def substep(max_dt):
    ...     dt = min(0.25, max_dt)
    ...     clock[0] += dt
    ...     return dt
    >>> run_for(2.0, substep, lambda: clock[0] < 0.7, lambda: 1.0, StopRule())
    (0.75, 'stopped')
    >>> run_for(0.6, substep, lambda: True, lambda: 1.0)  # no rule: to the end, the last step cut
    (0.6, 'max_time')
    """
    if rule is not None and not rule.begun:
        rule.begin(kinetic_energy)
    run = 0.0
    reason = "max_time"
    bar = progress_bar(progress, duration, measure, start)
    finished = False
    try:
        while run < duration:
            taken = substep(duration - run)
            run = run + taken if taken < duration - run else duration
            if bar is not None:
                bar.update(start + run)
            # the energy test costs a pass over the wet region: the rule asks for it only when needed
            ended = None if rule is None else rule.reason(moving(), kinetic_energy)
            if ended is not None:
                reason = ended
                break
        finished = True
    finally:
        if bar is not None and bar is not progress:
            bar.close(f"ended: {reason}" if finished else None)
    return run, reason
