"""Progress of a run: plain lines off a terminal (model time, wall time, volume, kinetic energy), a rich bar on one."""
import io
import re

import numpy as np
import pytest
from builders import inclined_strip, set_release

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.io import Recorder
from landlab_avalanche.progress import Progress, progress_bar

LINE = re.compile(
    r"^model time (?P<t>\d+\.\d\d) / (?P<end>\d+\.\d\d) s, wall (?P<wall>\d+\.\d) s, "
    r"volume (?P<volume>\S+) m3, kinetic energy (?P<energy>\S+) J(?:, ended: (?P<reason>\w+))?$"
)


def _sliding():
    """A mass sliding down a walled 35 deg strip with 25 deg friction: it keeps moving for seconds."""
    grid, s = inclined_strip(1.0, 35.0, -20.0, 20.0, rows=5)
    set_release(grid, np.where(s < -10.0, 1.0, 0.0))
    return AvalancheFlow(grid, basal_friction_angle=25.0)


def _lines(text):
    lines = text.splitlines()
    assert lines, "nothing was written"
    assert all(line.isprintable() for line in lines)  # no \r, no escape sequences
    parsed = [LINE.match(line) for line in lines]
    assert all(parsed), lines
    return parsed


def _check_marks(parsed, start, total):
    """Model time only increases, a line at (or just after) every 10 % of the run, the last one at its end."""
    times = np.array([float(m["t"]) for m in parsed])
    assert np.all(np.diff(times) > 0.0)
    reached = {int(np.floor(10.0 * (t - start) / total + 1e-6)) for t in times[:-1]}
    assert set(range(1, 10)) <= reached
    assert all(float(m["end"]) == pytest.approx(start + total, abs=0.005) for m in parsed)
    return times


def test_run_until_stopped_writes_plain_lines_of_the_four_quantities_off_a_terminal():
    flow = _sliding()
    out = io.StringIO()
    run = flow.run_until_stopped(2.0, progress=out)
    assert run == 2.0 and flow.stop_reason == "max_time"
    parsed = _lines(out.getvalue())
    times = _check_marks(parsed, 0.0, 2.0)
    assert times[-1] == pytest.approx(flow.elapsed_time, abs=0.005)
    # walls all round: every line's volume is the released one; the last energy is the flow's at the end
    for m in parsed:
        assert float(m["volume"]) == pytest.approx(flow.initial_volume, rel=1e-5)
    assert float(parsed[-1]["energy"]) == pytest.approx(flow.kinetic_energy, rel=1e-3)
    energies = [float(m["energy"]) for m in parsed]
    assert energies[-1] > energies[0] > 0.0  # the mass accelerates
    assert parsed[-1]["reason"] == "max_time" and all(m["reason"] is None for m in parsed[:-1])


def test_recorder_progress_follows_the_sub_steps_between_records():
    """One record interval longer than the run: the lines still come at every 10 % (the bar sees each sub-step)."""
    flow = _sliding()
    flow.run_one_step(0.5)  # the bar runs over the call, from the component's time
    out = io.StringIO()
    recorder = Recorder(flow, interval=10.0)
    recorder.run(2.0, until_stopped=True, progress=out)
    parsed = _lines(out.getvalue())
    times = _check_marks(parsed, 0.5, 2.0)
    assert times[0] > 0.5 and times[-1] == pytest.approx(2.5, abs=0.005)
    assert parsed[-1]["reason"] == recorder.stop_reason == "max_time"


def test_recorder_progress_without_until_stopped_writes_a_line_per_record_interval():
    flow = _sliding()
    out = io.StringIO()
    Recorder(flow, interval=0.25).run(2.0, progress=out)
    times = [float(m["t"]) for m in _lines(out.getvalue())]
    np.testing.assert_allclose(times, 0.25 * np.arange(1, 9))  # every record passes a 10 % mark


@pytest.mark.parametrize("how", ["flow", "recorder"])
def test_progress_false_prints_nothing(how, capsys):
    flow = _sliding()
    if how == "flow":
        flow.run_until_stopped(0.5, progress=False)
    else:
        Recorder(flow, interval=0.1).run(0.5, until_stopped=True, progress=False)
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_progress_true_writes_to_standard_error(capsys):
    _sliding().run_until_stopped(0.5, progress=True)
    captured = capsys.readouterr()
    assert captured.out == ""
    assert _lines(captured.err)[-1]["reason"] == "max_time"  # pytest's captured stderr is no terminal


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_terminal_gets_the_rich_bar_with_the_four_quantities():
    stream = _Terminal()
    bar = progress_bar(stream, 10.0, lambda: (22035.0, 1.5e7))
    assert bar.terminal
    for t in np.linspace(0.5, 10.0, 20):
        bar.update(t)
    bar.close("ended: max_time")
    text = stream.getvalue()
    assert "\x1b[" in text  # drawn in place, with escape sequences
    last, note = text.rsplit("\r", 1)[-1].splitlines()[:2]  # the bar's final state, then the note
    assert "100%" in last and "model 10.00/10.00 s" in last and "wall " in last
    assert "V 22035 m3" in last and "KE 1.5e+07 J" in last and "ended: max_time" in note


def test_the_stream_decides_terminal_or_plain_unless_told():
    measure = lambda: (1.0, 2.0)  # noqa: E731
    assert not Progress(1.0, measure, stream=io.StringIO()).terminal
    tty = Progress(1.0, measure, stream=_Terminal())
    tty.close()
    assert tty.terminal
    forced = Progress(1.0, measure, stream=_Terminal(), terminal=False)
    assert not forced.terminal


def test_measure_is_called_only_when_a_line_is_written():
    calls = []

    def measure():
        calls.append(1)
        return 1.0, 2.0

    out = io.StringIO()
    bar = Progress(100.0, measure, stream=out)
    for t in np.linspace(0.01, 100.0, 10000):
        bar.update(t)
    bar.close()
    assert len(calls) == len(out.getvalue().splitlines()) < 100


@pytest.mark.parametrize(
    "kw, match",
    [({"total": 0.0}, "total"), ({"measure": 3.0}, "measure"), ({"stream": object()}, "stream"),
     ({"line_fraction": 1.5}, "line_fraction"), ({"line_interval": -1.0}, "line_interval"),
     ({"start": float("nan")}, "start")],
)
def test_bad_progress_parameters_are_named(kw, match):
    args = {"total": 1.0, "measure": lambda: (0.0, 0.0), **kw}
    with pytest.raises(ValueError, match=match):
        Progress(**args)


def test_a_bad_progress_argument_is_named():
    flow = _sliding()
    with pytest.raises(ValueError, match="progress: must be True, False or a text stream"):
        flow.run_until_stopped(0.5, progress="yes")
    with pytest.raises(ValueError, match="progress: must be True, False or a text stream"):
        Recorder(flow, interval=0.1).run(0.5, progress=3)
