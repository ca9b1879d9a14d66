"""When a run ends: the one stop rule of ``run_until_stopped``, ``Recorder.run`` and the command line, and the loop it ends."""
import math

from ._validation import as_number, parse_number, positive
from .numerics.state import any_momentum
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


class RunMethods:
    """The runs of :class:`~landlab_avalanche.AvalancheFlow` that a stop rule may end (a mixin of the component).

    They drive the component's own sub-steps (``_substep``) and field sync
    (``_read_fields``, ``_write_fields``) through :func:`run_for`.
    """

    def run_until(self, time, stop_rule=None, progress=False):
        """Run until the model time :attr:`elapsed_time` reaches ``time``, or until ``stop_rule`` ends the run.

        The run lasts ``time - elapsed_time`` seconds, so :attr:`elapsed_time`
        is ``time`` at the end (to round-off) unless the rule ended the run
        before; why it ended is kept in :attr:`stop_reason`.

        Parameters
        ----------
        time : float
            Model time to run to (s), finite and later than :attr:`elapsed_time`.
        stop_rule : StopRule, optional
            What may end the run before (:class:`~landlab_avalanche.stop_rule.StopRule`),
            asked after every sub-step.  Its peak kinetic energy lasts as long
            as the rule, so that one rule carries through several calls (a
            :class:`~landlab_avalanche.io.Recorder` recording between output
            times).  None (default): only ``time`` ends the run.
        progress : bool, text stream or Progress, optional
            As in :meth:`run_until_stopped`; a
            :class:`~landlab_avalanche.progress.Progress` given is updated at
            every sub-step and left open for its owner to close.

        Returns
        -------
        float
            The duration run in this call (s).

        Examples
        --------
        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> from landlab_avalanche.stop_rule import StopRule
        >>> grid = RasterModelGrid((5, 5), xy_spacing=1.0)
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[12] = 0.5
        >>> flow = AvalancheFlow(grid, basal_friction_angle=30.0)
        >>> flow.run_until(0.25), flow.elapsed_time, flow.stop_reason
        (0.25, 0.25, 'max_time')
        >>> rule = StopRule()  # ends the run when the column has stopped
        >>> t = flow.run_until(60.0, rule)
        >>> flow.stop_reason, 0.25 < flow.elapsed_time < 60.0
        ('stopped', True)
        """
        time = as_number("time", time, "s")
        if not (math.isfinite(time) and time > self._elapsed):
            raise ValueError(f"time: must be finite and later than elapsed_time ({self._elapsed} s) (got {time})")
        if stop_rule is not None and not isinstance(stop_rule, StopRule):
            raise ValueError(f"stop_rule: must be a StopRule or None (got {type(stop_rule).__name__})")
        return self._run_for(time - self._elapsed, stop_rule, progress)

    def run_until_stopped(self, max_time, kinetic_energy_fraction=0.0, progress=False):
        """Run until the flow has stopped, or for at most ``max_time`` seconds.

        The flow has stopped when every velocity is exactly zero, or when the
        kinetic energy has fallen below ``kinetic_energy_fraction`` times its
        peak during this call (checked after every sub-step;
        :class:`~landlab_avalanche.stop_rule.StopRule`). Which of them ended
        the run, or that ``max_time`` did, is kept in :attr:`stop_reason`.

        Parameters
        ----------
        max_time : float
            Longest duration to run (s), finite and > 0.
        kinetic_energy_fraction : float, optional
            Fraction (-) in [0, 1) of the peak kinetic energy below which the
            flow counts as stopped; 0 (default) waits for a true stop.
            AvaFrame's default is 0.01.
        progress : bool or text stream, optional
            Show the progress (:class:`~landlab_avalanche.progress.Progress`:
            model time, wall time, volume and kinetic energy) on standard
            error (True) or on the text stream given: a rich progress bar
            in a terminal, a plain line every 10 % of ``max_time`` or 30 s
            of wall time elsewhere. False (default) prints nothing.

        Returns
        -------
        float
            The duration run in this call (s).

        Examples
        --------
        >>> import numpy as np
        >>> from landlab import RasterModelGrid
        >>> from landlab_avalanche import AvalancheFlow
        >>> grid = RasterModelGrid((5, 5), xy_spacing=1.0)
        >>> _ = grid.add_zeros("topographic__elevation", at="node")
        >>> h = grid.add_zeros("avalanche__flow_depth", at="node")
        >>> h[12] = 0.5  # a column on flat ground collapses and stops
        >>> flow = AvalancheFlow(grid, basal_friction_angle=30.0)
        >>> t = flow.run_until_stopped(60.0)
        >>> 0.0 < t < 60.0, float(np.abs(grid.at_node["avalanche__speed"]).max()), flow.stop_reason
        (True, 0.0, 'stopped')
        """
        max_time = positive("max_time", max_time, "s")
        return self._run_for(max_time, StopRule(kinetic_energy_fraction), progress)

    def _run_for(self, duration, rule, progress):
        """Run for at most ``duration`` s until ``rule`` (a StopRule, or None) ends the run (:func:`~landlab_avalanche.stop_rule.run_for`)."""
        self._read_fields()
        s = self._solver
        run, self._stop_reason = run_for(
            duration, self._substep, lambda: any_momentum(s.U, s.box, s.spans), lambda: self.kinetic_energy,
            rule, progress, lambda: (self.volume, self.kinetic_energy), self._elapsed,
        )
        self._elapsed += run
        self._clock = self._elapsed
        self._write_fields()
        return run

    @property
    def stop_reason(self):
        """Why the last :meth:`run_until_stopped` or :meth:`run_until` ended (None before the first).

        ``"stopped"``: every velocity was exactly zero; ``"kinetic_energy"``:
        the kinetic energy fell below ``kinetic_energy_fraction`` times its
        peak; ``"max_time"``: ``max_time`` (or the time asked) was reached first;
        ``"interrupted"``: the stop rule's ``interrupt`` asked to stop (a
        recording's run, on a signal).
        """
        return self._stop_reason
