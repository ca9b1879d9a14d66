"""When a run ends: the one stop rule of ``run_until_stopped``, ``Recorder.run`` and the command line."""
import math

from ._validation import as_number, parse_number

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
