"""Ensembles for hazard maps: one run file under many parameter sets, run on dask.distributed, as probabilities."""
import math
import os
import sys
import time

import numpy as np

from .config import build_flow  # noqa: F401 (also ensemble.build_flow, as documented)
from .fields import FLOW_DEPTH, MAX_FLOW_DEPTH, MAX_PRESSURE, MAX_SPEED, TOPOGRAPHY
from .parameters import PARAMETERS

#: The ``[vary]`` key of the release thickness (m); every other key is a physics keyword.
RELEASE_THICKNESS = "release_thickness"
#: The named distributions of random draws and their keys.
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncated_normal": ("mean", "std", "low", "high"),
}
#: The ways lists and ranges combine: every combination, or element by element.
COMBINATIONS = ("product", "zip")
#: Default peak pressures (kPa) whose exceedance is mapped: the Swiss hazard-zone limits.
PRESSURE_THRESHOLDS = (3.0, 30.0)
#: Default percentiles (%) of peak depth and peak speed.
PERCENTILES = (5.0, 50.0, 95.0)
#: The only interface the local cluster listens on: its scheduler, workers, nannies and HTTP servers.
LOOPBACK = "127.0.0.1"
#: The keys of a run file's ``[ensemble]`` table: (kind, meaning). Each is also an option of
#: ``landlab-avalanche ensemble`` (``tls_cert``: ``--tls-cert``), which wins over the table.
SETTINGS = {
    "scheduler": ("str", "local, serial or the address of a running dask scheduler (tcp:// or tls://host:port)"),
    "workers": ("count", "workers of the local cluster"),
    "dashboard": ("bool", "start the local cluster's dashboard (on 127.0.0.1) and print its link"),
    "tls_ca_file": ("path", "PEM file of the CA that signed the certificates of a tls:// scheduler"),
    "tls_cert": ("path", "PEM certificate of this client, for a tls:// scheduler"),
    "tls_key": ("path", "PEM private key of tls_cert (unencrypted)"),
}
#: The TLS keys of :data:`SETTINGS`, in the order they are reported.
TLS_KEYS = ("tls_ca_file", "tls_cert", "tls_key")
#: Per-member figures of the member table: (units, long name).
_MEMBER_FIGURES = {
    "runout_length": ("m", "horizontal distance from the top of the release to the farthest node reached"),
    "travel_angle": ("degree", "atan(drop / runout_length) from the top of the release to the farthest node"),
    "reached_area": ("m2", "horizontal area where the peak thickness reached the reach threshold"),
    "released_volume": ("m3", "volume released"),
    "volume_in_domain": ("m3", "volume in the domain at the end"),
    "volume_out": ("m3", "volume that left through open boundaries"),
    "volume_balance_error": ("1", "(volume in domain + volume out - released volume) / released volume"),
    "simulated_time": ("s", "time simulated until the flow stopped or max_time"),
    "substeps": ("1", "number of sub-steps (-1 where the member failed)"),
    "wall_time": ("s", "wall-clock time of the member's run, where it ran"),
}


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _values_of(key, spec, kind):
    """The values of one list or range of ``[vary]`` (None for a random draw)."""
    name = f"vary.{key}"
    if isinstance(spec, list):
        if not spec:
            raise ValueError(f"{name}: an empty list; give one value or more")
        for value in spec:
            _check_kind(name, value, kind)
        return [float(v) if kind == "number" else v for v in spec]
    if isinstance(spec, dict) and "range" in spec:
        if kind != "number":
            raise ValueError(f"{name}: a range needs a numeric parameter; give a list of {kind} values")
        unknown = sorted(set(spec) - {"range", "count"})
        if unknown:
            raise ValueError(f"{name}.{unknown[0]}: unknown key; a range has the keys range, count")
        bounds, count = spec["range"], spec.get("count")
        if not (isinstance(bounds, list) and len(bounds) == 2 and all(_is_number(b) for b in bounds)):
            raise ValueError(f"{name}.range: must be [first, last] (two numbers), got {bounds!r}")
        if not (isinstance(count, int) and not isinstance(count, bool) and count >= 2):
            raise ValueError(f"{name}.count: must be an integer >= 2 (values from first to last), got {count!r}")
        return [float(v) for v in np.linspace(float(bounds[0]), float(bounds[1]), count)]
    if isinstance(spec, dict) and "distribution" in spec:
        if kind != "number":
            raise ValueError(f"{name}: a distribution needs a numeric parameter; give a list of {kind} values")
        _check_distribution(name, spec)
        return None
    raise ValueError(
        f"{name}: must be a list of values, {{ range = [first, last], count = N }} or "
        f"{{ distribution = \"uniform\" | \"normal\" | \"truncated_normal\", ... }}, got {spec!r}"
    )


def _check_kind(name, value, kind):
    if kind == "number" and not _is_number(value):
        shown = f"the string {value!r}" if isinstance(value, str) else repr(value)
        raise ValueError(f"{name}: values must be numbers, got {shown}")
    if kind == "bool" and not isinstance(value, bool):
        raise ValueError(f"{name}: values must be true or false, got {value!r}")
    if kind == "str" and not isinstance(value, str):
        raise ValueError(f"{name}: values must be strings, got {value!r}")


def _check_distribution(name, spec):
    law = spec["distribution"]
    if law not in DISTRIBUTIONS:
        raise ValueError(f"{name}.distribution: must be one of {', '.join(DISTRIBUTIONS)} (got {law!r})")
    keys = DISTRIBUTIONS[law]
    unknown = sorted(set(spec) - {"distribution", *keys})
    if unknown:
        raise ValueError(f"{name}.{unknown[0]}: unknown key; {law} has the keys {', '.join(keys)}")
    for key in keys:
        if key not in spec:
            raise ValueError(f"{name}.{key}: missing ({law} needs {', '.join(keys)})")
        if not _is_number(spec[key]) or not math.isfinite(spec[key]):
            raise ValueError(f"{name}.{key}: must be a finite number, got {spec[key]!r}")
    if "std" in spec and not spec["std"] > 0.0:
        raise ValueError(f"{name}.std: must be > 0 (got {spec['std']:g})")
    if "low" in spec and not spec["low"] < spec["high"]:
        raise ValueError(f"{name}: need low < high (got {spec['low']:g}, {spec['high']:g})")
    if law == "truncated_normal":
        mass = _normal_mass(spec)
        if mass < 1e-3:
            raise ValueError(f"{name}: [low, high] holds only {mass:.2g} of the normal's probability; "
                             "move the bounds toward the mean (at least 0.001 is needed)")


def _normal_mass(spec):
    """The probability of [low, high] under the normal of mean and std."""
    def cdf(x):
        return 0.5 * (1.0 + math.erf((x - spec["mean"]) / (spec["std"] * math.sqrt(2.0))))

    return cdf(spec["high"]) - cdf(spec["low"])


def _draw(spec, rng, n):
    """``n`` draws of one distribution of ``[vary]`` (truncated normal: by rejection)."""
    law = spec["distribution"]
    if law == "uniform":
        return rng.uniform(spec["low"], spec["high"], n)
    if law == "normal":
        return rng.normal(spec["mean"], spec["std"], n)
    out = np.empty(n)
    todo = np.arange(n)
    while todo.size:
        value = rng.normal(spec["mean"], spec["std"], todo.size)
        inside = (value >= spec["low"]) & (value <= spec["high"])
        out[todo[inside]] = value[inside]
        todo = todo[~inside]
    return out


def members_of(vary, config):
    """The parameter sets of an ensemble from a ``[vary]`` table: a list of {key: value}.

    Parameters
    ----------
    vary : dict
        The ``[vary]`` table. Each key is a keyword of AvalancheFlow (the
        ``[physics]`` table, its units) or ``release_thickness`` (m), with
        one of:

        - a list of values: ``voellmy_mu = [0.15, 0.2, 0.25]`` (strings and
          booleans too: ``yield_criterion = ["matsuoka_nakai", "drucker_prager"]``);
        - a range of evenly spaced values, both ends included:
          ``voellmy_xi = { range = [1000, 4000], count = 4 }``;
        - a random draw: ``{ distribution = "uniform", low = .., high = .. }``,
          ``{ distribution = "normal", mean = .., std = .. }`` or
          ``{ distribution = "truncated_normal", mean = .., std = .., low = .., high = .. }``.

        Three keys are not parameters: ``combine`` (``"product"``, the
        default: every combination of the lists and ranges; ``"zip"``: their
        first values together, then their second values, ..., all of one
        length), ``members`` (the number of random draws, default 1; needed
        with a distribution) and ``seed`` (an integer, needed with a
        distribution). The ensemble is every combination of the lists and
        ranges, each with ``members`` random draws (combinations outer,
        draws inner); the draws are made with ``numpy.random.default_rng(seed)``,
        all draws of one key at once, keys in alphabetical order.
    config : dict
        The checked run configuration (:func:`landlab_avalanche.config.check_config`):
        ``release_thickness`` needs a release that takes a thickness (polygons, mask, slope).

    Returns
    -------
    list of dict
        One {key: value} per member, every key of ``vary`` in each.

    Examples
    --------
    >>> from landlab_avalanche.ensemble import members_of
    >>> config = {"physics": {"voellmy_mu": 0.155, "voellmy_xi": 4000.0}, "release": {"raster": None}}
    >>> members_of({"voellmy_mu": [0.2, 0.3], "voellmy_xi": {"range": [1000, 2000], "count": 2}}, config)
    [{'voellmy_mu': 0.2, 'voellmy_xi': 1000.0}, {'voellmy_mu': 0.2, 'voellmy_xi': 2000.0}, {'voellmy_mu': 0.3, 'voellmy_xi': 1000.0}, {'voellmy_mu': 0.3, 'voellmy_xi': 2000.0}]
    >>> members_of({"voellmy_mu": [0.2, 0.3], "voellmy_xi": [1000, 2000], "combine": "zip"}, config)
    [{'voellmy_mu': 0.2, 'voellmy_xi': 1000.0}, {'voellmy_mu': 0.3, 'voellmy_xi': 2000.0}]
    >>> members_of({"voellmy_mu": {"distribution": "uniform", "low": 0.1, "high": 0.3}}, config)
    Traceback (most recent call last):
    ...
    ValueError: vary.members: needed with a distribution (the number of random draws, an integer >= 1)
    """
    import itertools

    if not isinstance(vary, dict) or not vary:
        raise ValueError(f"[vary]: must be a table of the parameters to vary, got {vary!r}")
    vary = dict(vary)
    combine = vary.pop("combine", "product")
    draws = vary.pop("members", None)
    seed = vary.pop("seed", None)
    if combine not in COMBINATIONS:
        raise ValueError(f"vary.combine: must be one of {', '.join(COMBINATIONS)} (got {combine!r})")
    if not vary:
        raise ValueError("[vary]: names no parameter to vary (give e.g. voellmy_mu = [0.15, 0.2])")
    grid_axes, random = {}, {}
    for key, spec in vary.items():
        if key == RELEASE_THICKNESS:
            if config["release"].get("raster") is not None:
                raise ValueError("vary.release_thickness: a thickness raster gives its own thickness; release by "
                                 "polygons, a mask or the slope rule to vary it")
            kind = "number"
        elif key in PARAMETERS:
            kind = {"choice": "str"}.get(PARAMETERS[key].kind, PARAMETERS[key].kind)
        else:
            import difflib

            known = [*PARAMETERS, RELEASE_THICKNESS]
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"did you mean {close[0]}?" if close else "vary a keyword of AvalancheFlow or release_thickness"
            raise ValueError(f"vary.{key}: unknown parameter; {hint}")
        values = _values_of(key, spec, kind)
        if values is None:
            random[key] = spec
        else:
            grid_axes[key] = values
    if random:
        if not (isinstance(draws, int) and not isinstance(draws, bool) and draws >= 1):
            raise ValueError("vary.members: needed with a distribution (the number of random draws, an integer >= 1)"
                             + ("" if draws is None else f"; got {draws!r}"))
        if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
            raise ValueError("vary.seed: needed with a distribution (an integer >= 0, so that the draws repeat)"
                             + ("" if seed is None else f"; got {seed!r}"))
    elif draws is not None or seed is not None:
        raise ValueError(f"vary.{'members' if draws is not None else 'seed'}: only with a distribution "
                         "(lists and ranges give the members themselves)")
    keys = list(grid_axes)
    if combine == "zip" and keys:
        lengths = {k: len(v) for k, v in grid_axes.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError("vary.combine: \"zip\" needs lists and ranges of one length, got "
                             + ", ".join(f"{k} {n}" for k, n in lengths.items()))
        combos = [dict(zip(keys, values)) for values in zip(*grid_axes.values())]
    else:
        combos = [dict(zip(keys, values)) for values in itertools.product(*grid_axes.values())]
    draws = draws or 1
    members = [dict(combo) for combo in combos for _ in range(draws)]
    if random:
        rng = np.random.default_rng(seed)
        for key in sorted(random):
            values = _draw(random[key], rng, len(members))
            for member, value in zip(members, values):
                member[key] = float(value)
    return [{key: member[key] for key in vary} for member in members]


def load_ensemble(path):
    """Read an ensemble file: a run file (:func:`landlab_avalanche.config.load_config`) with a ``[vary]`` table.

    Parameters
    ----------
    path : str or path-like
        The TOML file; its relative paths start from its own directory.

    Returns
    -------
    config : dict
        The checked run configuration (without ``[vary]``).
    members : list of dict
        The parameter sets, from :func:`members_of`.
    vary : dict
        The ``[vary]`` table as written.

    Notes
    -----
    The file's ``[ensemble]`` table, if any, is checked here too (a bad key
    is refused before anything runs); :func:`load_settings` returns it.
    """
    from .config import check_config, read_toml

    path = os.fspath(path)
    raw, base = read_toml(path)
    if "vary" not in raw:
        raise ValueError(f"[vary]: {path} has no [vary] table; it names the parameters to vary "
                         "(e.g. voellmy_mu = [0.15, 0.2, 0.25])")
    vary = raw.pop("vary")
    check_settings(raw.pop("ensemble", {}), base=base)
    config = check_config(raw, base=base)
    return config, members_of(vary, config), vary


def check_settings(table, base="."):
    """The ``[ensemble]`` table of a run file, checked: where and how the members run.

    Parameters
    ----------
    table : dict
        {key: value} with the keys of :data:`SETTINGS`, each optional:
        ``scheduler`` (a string: ``"local"``, ``"serial"`` or an address,
        ``tcp://host:port`` or ``tls://host:port``), ``workers`` (an integer
        >= 1), ``dashboard`` (true or false), ``tls_ca_file``, ``tls_cert``
        and ``tls_key`` (paths of PEM files, for a ``tls://`` scheduler).
    base : str
        Directory that relative paths start from (the run file's).

    Returns
    -------
    dict
        Every key of :data:`SETTINGS`, None where the table does not give it;
        the paths made absolute (whether the files exist and hold what they
        should is checked where they are used, :func:`tls_security`).

    Examples
    --------
    >>> from landlab_avalanche.ensemble import check_settings
    >>> check_settings({"scheduler": "tls://cluster:8786", "tls_cert": "client.pem"}, base="/certs")["tls_cert"]
    '/certs/client.pem'
    >>> check_settings({"tls_crt": "client.pem"})
    Traceback (most recent call last):
    ...
    ValueError: ensemble.tls_crt: unknown key; did you mean tls_cert?
    >>> check_settings({"dashboard": "yes"})
    Traceback (most recent call last):
    ...
    ValueError: ensemble.dashboard: must be true or false, got 'yes'
    """
    import difflib

    if not isinstance(table, dict):
        raise ValueError(f"[ensemble]: must be a table of keys ({', '.join(SETTINGS)}), got {table!r}")
    out = dict.fromkeys(SETTINGS)
    for key, value in table.items():
        name = f"ensemble.{key}"
        if key not in SETTINGS:
            close = difflib.get_close_matches(key, list(SETTINGS), n=1)
            hint = f"did you mean {close[0]}?" if close else f"known keys are {', '.join(SETTINGS)}"
            raise ValueError(f"{name}: unknown key; {hint}")
        kind = SETTINGS[key][0]
        if kind == "bool" and not isinstance(value, bool):
            raise ValueError(f"{name}: must be true or false, got {value!r}")
        if kind == "count" and not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
            raise ValueError(f"{name}: must be an integer >= 1, got {value!r}")
        if kind in ("str", "path") and not (isinstance(value, str) and value.strip()):
            raise ValueError(f"{name}: must be a non-empty string ({SETTINGS[key][1]}), got {value!r}")
        out[key] = os.path.abspath(os.path.join(base, value)) if kind == "path" else value
    return out


def load_settings(path):
    """The checked ``[ensemble]`` table of the run file at ``path`` (:func:`check_settings`; all None without one).

    Parameters
    ----------
    path : str or path-like
        The TOML file; its relative paths start from its own directory.

    Returns
    -------
    dict
    """
    from .config import read_toml

    raw, base = read_toml(os.fspath(path))
    return check_settings(raw.get("ensemble", {}), base=base)


def member_config(config, parameters):
    """The run configuration of one member: ``config`` with the member's ``parameters`` set.

    Parameters
    ----------
    config : dict
        A checked run configuration (left unchanged).
    parameters : dict
        {physics keyword (its units): value} and ``release_thickness`` (m),
        which becomes ``release.thickness``.

    Returns
    -------
    dict

    Examples
    --------
    >>> from landlab_avalanche.ensemble import member_config
    >>> one = member_config({"physics": {"voellmy_mu": 0.155}, "release": {"thickness": None}},
    ...                     {"voellmy_mu": 0.3, "release_thickness": 1.5})
    >>> one["physics"]["voellmy_mu"], one["release"]["thickness"]
    (0.3, 1.5)
    """
    out = {table: dict(keys) for table, keys in config.items()}
    for key, value in parameters.items():
        if key == RELEASE_THICKNESS:
            out["release"]["thickness"] = value
        else:
            out["physics"][key] = value
    return out


def run_member(config, parameters, reach_threshold):
    """Run one member to rest and return its peak fields and figures (never raises for bad parameters).

    Parameters
    ----------
    config : dict
        The checked run configuration of the ensemble.
    parameters : dict
        The member's parameters ({key of ``[vary]``: value}).
    reach_threshold : float
        Peak thickness (m) from which a node counts as reached (and a node of
        the initial thickness as released) for the runout.

    Returns
    -------
    dict
        ``error`` (None, or the message of the error that stopped the member),
        the peak fields ``max_flow_depth`` (m), ``max_speed`` (m/s) and
        ``max_pressure`` (Pa) as 1-d arrays over the nodes, and the figures
        of the member table (runout, volumes, times).
    """
    import warnings

    from .runout import reach

    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            flow = build_flow(member_config(config, parameters))
            grid = flow.grid
            released = grid.at_node[FLOW_DEPTH] >= reach_threshold
            flow.run_until_stopped(config["run"]["max_time"], kinetic_energy_fraction=config["run"]["stop_fraction"])
    except Exception as error:  # noqa: BLE001 - a member's failure is reported, not raised
        return {"error": f"{type(error).__name__}: {error}", "wall_time": time.perf_counter() - start}
    depth = grid.at_node[MAX_FLOW_DEPTH].copy()
    reached = depth >= reach_threshold
    _, _, length, fall = reach(grid.x_of_node, grid.y_of_node, grid.at_node[TOPOGRAPHY], released, reached)
    released_volume = flow.initial_volume
    return {
        "error": None,
        "max_flow_depth": depth,
        "max_speed": grid.at_node[MAX_SPEED].copy(),
        "max_pressure": grid.at_node[MAX_PRESSURE].copy(),
        "stop_reason": flow.stop_reason,
        "runout_length": length,
        "travel_angle": math.degrees(math.atan2(fall, length)) if length > 0.0 else math.nan,
        "reached_area": float(np.count_nonzero(reached)) * grid.dx * grid.dy,
        "released_volume": released_volume,
        "volume_in_domain": flow.volume,
        "volume_out": flow.volume_out,
        "volume_balance_error": flow.volume_balance_error,
        "simulated_time": flow.elapsed_time,
        "substeps": flow.number_of_substeps,
        "wall_time": time.perf_counter() - start,
    }


class MemberProgress:
    """Progress over the members of an ensemble: a rich bar in a terminal, plain lines elsewhere.

    As :class:`landlab_avalanche.progress.Progress` does for model time: in a
    terminal a bar with the members done, those failed and the wall time;
    elsewhere one line whenever another ``line_fraction`` of the members is
    done or ``line_interval`` s of wall time have passed, and at :meth:`close`
    the final state if no line showed it yet; the lines hold no control characters.

    Parameters
    ----------
    total : int
        Number of members.
    stream : text stream, optional
        Where to write (default ``sys.stderr``).
    terminal : bool, optional
        Draw the rich bar (True) or write lines (False); default whether
        ``stream`` is a terminal.
    line_fraction : float, optional
        Fraction (-) of the members between two plain lines (default 0.1).
    line_interval : float, optional
        Wall time (s) after which a plain line is written anyway (default 30).

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> bar = MemberProgress(4, stream=out, line_fraction=0.5)
    >>> for done in range(1, 5):
    ...     bar.update(done, failed=int(done > 2))
    >>> bar.close()
    >>> for line in out.getvalue().splitlines():
    ...     print(line[:line.index(", wall")])
    members 2 / 4 done
    members 4 / 4 done, 1 failed
    """

    def __init__(self, total, stream=None, terminal=None, line_fraction=0.1, line_interval=30.0):
        from .progress import is_terminal

        self._total = int(total)
        self._stream = sys.stderr if stream is None else stream
        self._terminal = is_terminal(self._stream) if terminal is None else bool(terminal)
        self._fraction, self._interval = float(line_fraction), float(line_interval)
        self._began = self._shown = time.perf_counter()
        self._next = self._fraction
        self._done = self._failed = 0
        self._closed = False
        if self._terminal:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

            console = Console(file=self._stream, force_terminal=True)
            self._bar = Progress(TextColumn("members"), BarColumn(bar_width=20), MofNCompleteColumn(),
                                 TextColumn("{task.fields[status]}", markup=False), console=console,
                                 auto_refresh=False, redirect_stdout=False, redirect_stderr=False)
            self._task = self._bar.add_task("", total=self._total, status="")
            self._bar.start()

    def _status(self, now):
        failed = f", {self._failed} failed" if self._failed else ""
        return failed, f"wall {now - self._began:.1f} s"

    def update(self, done, failed=0):
        """Tell the progress how many members are done (and how many of them failed)."""
        if self._closed:
            return
        self._done, self._failed = int(done), int(failed)
        now = time.perf_counter()
        if self._terminal:
            failed, wall = self._status(now)
            self._bar.update(self._task, completed=self._done, status=f"{failed.lstrip(', ')}  {wall}", refresh=True)
            return
        fraction = self._done / self._total
        if fraction >= self._next * (1.0 - 1e-12) or now - self._shown >= self._interval:
            self._line(now)
            self._next = (math.floor(fraction / self._fraction * (1.0 + 1e-12)) + 1) * self._fraction

    def _line(self, now):
        failed, wall = self._status(now)
        self._stream.write(f"members {self._done} / {self._total} done{failed}, {wall}\n")
        self._stream.flush()
        self._shown = now
        self._written = (self._done, self._failed)

    def close(self):
        """Show the final state and end the progress."""
        if self._closed:
            return
        self._closed = True
        if self._terminal:
            self._bar.stop()
        elif getattr(self, "_written", None) != (self._done, self._failed):
            self._line(time.perf_counter())


def _distributed(scheduler):
    """The distributed module, or the error that names the extra it comes with."""
    try:
        import distributed
    except ImportError:
        raise ValueError(f"scheduler: {scheduler!r} needs dask and distributed, which are not installed; "
                         "pip install 'landlab_avalanche[ensemble]', or use scheduler=\"serial\" (--scheduler serial)") from None
    return distributed


def _is_tls(scheduler):
    return isinstance(scheduler, str) and scheduler.startswith("tls://")


def tls_security(tls_ca_file, tls_cert, tls_key):
    """A ``distributed.Security`` for a ``tls://`` scheduler from PEM files, checked before any connection.

    Parameters
    ----------
    tls_ca_file : str or path-like
        Certificate of the CA (PEM) that signed the certificates of the
        scheduler and its workers: the client trusts those only.
    tls_cert : str or path-like
        This client's certificate (PEM), signed by a CA the scheduler trusts:
        dask's TLS is mutual, a scheduler refuses a client without one.
    tls_key : str or path-like
        The private key of ``tls_cert`` (PEM, unencrypted: dask reads it
        without a passphrase).

    Returns
    -------
    distributed.Security
        The files as the client's, with ``require_encryption=True`` (the
        client opens no connection but TLS); for :func:`run_ensemble`'s
        ``security``.

    Examples
    --------
    >>> from landlab_avalanche.ensemble import tls_security
    >>> tls_security("ca.pem", "client.pem", None)
    Traceback (most recent call last):
    ...
    ValueError: tls_key: missing; tls_cert needs its private key (tls_key)
    >>> tls_security("missing-ca.pem", "client.pem", "client-key.pem")
    Traceback (most recent call last):
    ...
    ValueError: tls_ca_file: no such file: missing-ca.pem
    """
    files = {key: (key, None if path is None else os.fspath(path))
             for key, path in zip(TLS_KEYS, (tls_ca_file, tls_cert, tls_key))}
    return _tls_security(files)


def _tls_security(files):
    """The Security of ``files`` ({key of TLS_KEYS: (name to report, path or None)}), every file checked."""
    import ssl

    (ca_name, ca), (cert_name, cert), (key_name, key) = (files[k] for k in TLS_KEYS)
    if cert is not None and key is None:
        raise ValueError(f"{key_name}: missing; {cert_name} needs its private key ({key_name})")
    if key is not None and cert is None:
        raise ValueError(f"{cert_name}: missing; {key_name} is the key of a certificate, give it ({cert_name})")
    if ca is None:
        raise ValueError(f"{ca_name}: missing; a tls:// scheduler needs the certificate of the CA that signed "
                         "its certificate (PEM)")
    if cert is None:
        raise ValueError(f"{cert_name}, {key_name}: missing; a tls:// scheduler needs this client's certificate "
                         "and its key (PEM; dask's TLS is mutual)")
    for name, path in files.values():
        if not os.path.isfile(path):
            raise ValueError(f"{name}: no such file: {path}")
    for name, path in ((ca_name, ca), (cert_name, cert)):
        try:
            ssl.create_default_context(cafile=path)
        except ssl.SSLError:
            raise ValueError(f"{name}: {path} holds no PEM certificate") from None
    with open(key, "rb") as f:
        if b"PRIVATE KEY-----" not in f.read():
            raise ValueError(f"{key_name}: {key} holds no PEM private key")

    def no_passphrase():
        raise ValueError(f"{key_name}: {key} is encrypted; dask reads the key without a passphrase, "
                         "give it unencrypted (readable by you only)")

    try:
        ssl.create_default_context(ssl.Purpose.SERVER_AUTH).load_cert_chain(cert, key, password=no_passphrase)
    except ssl.SSLError as error:
        if getattr(error, "reason", None) == "KEY_VALUES_MISMATCH":
            raise ValueError(f"{key_name}: {key} is not the key of the certificate {cert} ({cert_name})") from None
        raise ValueError(f"{cert_name}, {key_name}: {cert} and {key} do not load as a certificate and its key "
                         f"({error})") from None
    distributed = _distributed("tls://")
    return distributed.Security(tls_ca_file=os.path.abspath(ca), tls_client_cert=os.path.abspath(cert),
                                tls_client_key=os.path.abspath(key), require_encryption=True)


def security_for(scheduler, files, scheduler_name="scheduler"):
    """The Security for ``scheduler`` from ``files`` ({key of TLS_KEYS: (name, path or None)}): None unless tls://.

    A tls:// scheduler needs the three files; any of them with another
    scheduler is refused (a ValueError naming it, the scheduler and what is allowed).
    """
    if not _is_tls(scheduler):
        given = [name for key, (name, path) in files.items() if path is not None]
        if given:
            where = " (the local cluster listens on 127.0.0.1 only and uses no TLS)" if scheduler == "local" else ""
            raise ValueError(f"{given[0]}: only with a tls:// scheduler (tls://host:port), got {scheduler_name} "
                             f"{scheduler}{where}")
        return None
    if all(path is None for _, path in files.values()):
        names = [files[key][0] for key in TLS_KEYS]
        raise ValueError(f"{scheduler_name}: {scheduler} is a TLS scheduler; give {names[0]}, {names[1]} and "
                         f"{names[2]} too (PEM files: the CA that signed its certificate, this client's certificate "
                         "and its key)")
    return _tls_security(files)


def check_dashboard(dashboard, scheduler, name="dashboard", scheduler_name="scheduler"):
    """Refuse a dashboard where there is none to start (not the local cluster), or without bokeh."""
    if not (dashboard is None or isinstance(dashboard, bool) or callable(dashboard)):
        raise ValueError(f"{name}: must be True, False or a function to call with the link, got {dashboard!r}")
    if not dashboard:
        return
    if not (isinstance(scheduler, str) and scheduler == "local"):
        raise ValueError(f"{name}: only with the local cluster (scheduler local; a running scheduler serves its "
                         f"own dashboard, serial runs no dask), got {scheduler_name} {scheduler}")
    import importlib

    _distributed(scheduler)
    try:
        importlib.import_module("distributed.dashboard.scheduler")
    except ImportError as error:
        raise ValueError(f"{name}: needs bokeh >= 3.1 (pip install bokeh), which dask could not load ({error})") \
            from None


def _check_where(scheduler, security, dashboard):
    """run_ensemble's scheduler, security and dashboard, refused together before anything runs."""
    if security is not None:
        if not _is_tls(scheduler):
            what = " (a distributed.Client brings its own)" if not isinstance(scheduler, str) else ""
            raise ValueError(f"security: only with a tls:// scheduler address{what}, got scheduler={scheduler!r}")
        distributed = _distributed(scheduler)
        if not isinstance(security, distributed.Security):
            raise ValueError(f"security: must be a distributed.Security (e.g. tls_security(tls_ca_file, tls_cert, "
                             f"tls_key)), got {type(security).__name__}")
    elif _is_tls(scheduler):
        raise ValueError(f"security: the tls:// scheduler {scheduler} needs a distributed.Security with its CA and "
                         "this client's certificate and key: security=tls_security(tls_ca_file, tls_cert, tls_key)")
    check_dashboard(dashboard, scheduler)


def _client(scheduler, n_workers, security=None, dashboard=False):
    """(client, things to close) for a scheduler: "local", an address, or a distributed.Client.

    The local cluster listens on :data:`LOOPBACK` only: its scheduler, its
    workers and their nannies at free ports, and the scheduler's HTTP server
    (health, metrics and dask's info pages on the workers, tasks and logs;
    the bokeh dashboard only with ``dashboard``, whose
    link then goes to ``dashboard(link)``, or to standard error for True).
    """
    distributed = _distributed(scheduler)
    if isinstance(scheduler, distributed.Client):
        return scheduler, []
    if scheduler == "local":
        workers = (os.cpu_count() or 1) if n_workers is None else n_workers
        if not (isinstance(workers, int) and workers >= 1):
            raise ValueError(f"n_workers: must be an integer >= 1, got {n_workers!r}")
        cluster = distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, protocol="tcp://", host=LOOPBACK,
            # the scheduler's HTTP server is always started: at a free port of the loopback, bokeh only if asked
            dashboard_address=f"{LOOPBACK}:0", scheduler_kwargs={"dashboard": bool(dashboard)},
            worker_dashboard_address=None,
            env={"OMP_NUM_THREADS": "1"},  # one member per core: no OpenMP threads on top
        )
        closing = [cluster]
        try:
            client = distributed.Client(cluster)
            closing.insert(0, client)
            if dashboard:
                link = client.dashboard_link
                if callable(dashboard):
                    dashboard(link)
                else:
                    print(f"dashboard: {link} (on {LOOPBACK}: this machine only)", file=sys.stderr, flush=True)
        except BaseException:
            for thing in closing:
                thing.close()
            raise
        return client, closing
    if not (isinstance(scheduler, str) and ":" in scheduler):
        raise ValueError(f"scheduler: must be \"local\", \"serial\", the address of a dask scheduler "
                         f"(tcp://host:8786 or tls://host:8786) or a distributed.Client, got {scheduler!r}")
    try:
        client = distributed.Client(scheduler, security=security)
    except OSError as error:  # refused, reset, timed out, a TLS handshake that failed
        hint = ("; check that the CA that signed its certificate is tls_ca_file and that it trusts this client's "
                "certificate" if _is_tls(scheduler) else
                "; if the scheduler uses TLS, give its tls:// address and the certificates")
        raise OSError(f"scheduler: cannot connect to {scheduler} ({type(error).__name__}: {error}){hint}") from None
    return client, [client]


def run_ensemble(
    config, members, scheduler="local", n_workers=None, progress=False, reach_threshold=None,
    pressure_thresholds=PRESSURE_THRESHOLDS, percentiles=PERCENTILES, security=None, dashboard=False,
):
    """Run every member of an ensemble and map how often each cell is reached.

    Parameters
    ----------
    config : dict
        Checked run configuration (:func:`landlab_avalanche.config.check_config`);
        its ``[run]`` table gives each member's ``max_time`` (s) and ``stop_fraction`` (-).
    members : list of dict
        Parameter sets (:func:`members_of`), one per member.
    scheduler : {"local", "serial"} or str or distributed.Client
        ``"local"`` (default): a dask ``LocalCluster`` of ``n_workers``
        processes of one thread each (OMP_NUM_THREADS=1 in them), every
        socket of it on 127.0.0.1 (:data:`LOOPBACK`);
        ``"serial"``: one member after the other in this process, without
        dask; an address (``"tcp://host:8786"``, or ``"tls://host:8786"``
        with ``security``): an existing scheduler, whose
        workers must read the run file's paths (DEM, release) as given; or a
        ``distributed.Client`` to use (left open). Each member is one task; a
        worker that dies is replaced (by its nanny) and its members run again
        elsewhere (dask's ``distributed.scheduler.allowed-failures``, 3, bounds
        how often; past it the member is reported as failed).
    n_workers : int, optional
        Workers of the local cluster (default: the number of CPUs).
    progress : bool or text stream
        Show the progress over members (:class:`MemberProgress`) on standard
        error (True) or on the stream given.
    reach_threshold : float, optional
        Peak thickness (m) from which a node counts as reached
        (default :data:`landlab_avalanche.runs.RUNOUT_THRESHOLD`, 0.01 m).
    pressure_thresholds : sequence of float
        Peak pressures (kPa) whose exceedance probability is mapped.
    percentiles : sequence of float
        Percentiles (%, in [0, 100]) of peak depth and peak speed mapped.
        They need every member's peak depth and speed in memory until the
        end (16 bytes per node and member); with none (``()``) the client
        holds a few integers per node, whatever the number of members.
    security : distributed.Security, optional
        For a ``tls://`` scheduler, and only for one: the CA and this
        client's certificate and key (:func:`tls_security` makes it from
        PEM files and checks them).
    dashboard : bool or callable
        Start the local cluster's bokeh dashboard (on 127.0.0.1, at a free
        port; it needs bokeh) and print its link on standard error (True),
        or call ``dashboard(link)`` with it. Default False: no dashboard;
        the scheduler's HTTP server (health, metrics, dask's info pages),
        which dask always starts, still listens on 127.0.0.1. Only with
        ``scheduler="local"``.

    Returns
    -------
    xarray.Dataset
        See :func:`aggregate`. Members that failed are in the member table
        with their parameters and error (``error``), and count in no map.

    Examples
    --------
    >>> from landlab_avalanche.ensemble import run_ensemble
    >>> run_ensemble({}, [], scheduler="serial")
    Traceback (most recent call last):
    ...
    ValueError: members: the ensemble has no member
    >>> run_ensemble({}, [{"voellmy_mu": 0.2}], scheduler="tls://cluster:8786")
    Traceback (most recent call last):
    ...
    ValueError: security: the tls:// scheduler tls://cluster:8786 needs a distributed.Security with its CA and this client's certificate and key: security=tls_security(tls_ca_file, tls_cert, tls_key)

    Notes
    -----
    Results are put in member order before any sum, so the maps do not
    depend on the order in which members finish: the same members (the same
    seed) give the same Dataset on any scheduler, to the last bit, but for the
    wall times.
    """
    import warnings

    from ._validation import positive

    if not members:
        raise ValueError("members: the ensemble has no member")
    _check_where(scheduler, security, dashboard)
    if reach_threshold is None:
        from .runs import RUNOUT_THRESHOLD

        reach_threshold = RUNOUT_THRESHOLD
    reach_threshold = positive("reach_threshold", reach_threshold, "m")
    pressure_thresholds = [positive("pressure_thresholds", p, "kPa") for p in pressure_thresholds]
    percentiles = [float(q) for q in percentiles]
    if any(not 0.0 <= q <= 100.0 for q in percentiles):
        raise ValueError(f"percentiles: must lie in [0, 100] (%), got {percentiles}")
    start = time.perf_counter()
    if progress is True:
        bar = MemberProgress(len(members))
    elif progress is False or progress is None:
        bar = None
    elif callable(getattr(progress, "write", None)):
        bar = MemberProgress(len(members), stream=progress)
    else:
        raise ValueError(f"progress: must be True, False or a text stream to write to (got {progress!r})")
    tally = _Tally(len(members), reach_threshold, pressure_thresholds, percentiles)

    def done(index, result):
        tally.add(index, result)
        if bar is not None:
            bar.update(tally.done, tally.failed)

    from .interrupt import Interrupted

    stopped_by = None
    try:
        if scheduler == "serial":
            for index, parameters in enumerate(members):
                done(index, run_member(config, parameters, reach_threshold))
        else:
            _run_on_dask(scheduler, n_workers, config, members, reach_threshold, done, security, dashboard)
    except Interrupted as stop:  # SIGINT, SIGTERM (interrupt.SignalStop(raise_now=True)): keep the members done
        stopped_by = stop.name
        if tally.done == 0:
            raise
    finally:
        if bar is not None:
            bar.close()
    for index, result in enumerate(tally.results):
        if result is not None and result["error"] is not None:
            warnings.warn(f"ensemble: member {index} ({_plain_parameters(members[index])}) failed: {result['error']}",
                          stacklevel=2)
    ds = _dataset(config, members, tally)
    ds.attrs["ensemble_wall_time"] = time.perf_counter() - start  # s, the whole ensemble, where it was called
    if stopped_by is not None:
        ds.attrs["stopped_by"] = stopped_by
    return ds


def _plain_parameters(parameters):
    """``key = value, ...`` of a member's parameters."""
    return ", ".join(f"{k} = {v:g}" if _is_number(v) else f"{k} = {v!r}" for k, v in parameters.items())


def _run_on_dask(scheduler, n_workers, config, members, reach_threshold, done, security=None, dashboard=False):
    """Submit one task per member and hand each result to ``done(index, result)`` as it arrives."""
    import uuid

    client, closing = _client(scheduler, n_workers, security, dashboard)
    try:
        import distributed

        token = uuid.uuid4().hex[:8]
        config_future = client.scatter(config, broadcast=True)
        futures, index_of = [], {}
        for index, parameters in enumerate(members):
            future = client.submit(run_member, config_future, parameters, reach_threshold,
                                   key=f"avalanche-member-{index}-{token}", pure=False)
            futures.append(future)
            index_of[future.key] = index
        for future in distributed.as_completed(futures):
            index = index_of[future.key]
            try:
                result = future.result()
            except Exception as error:  # noqa: BLE001 - e.g. KilledWorker: the member failed, not the ensemble
                result = {"error": f"{type(error).__name__}: {error}", "wall_time": math.nan}
            done(index, result)
            future.release()
    finally:
        for thing in closing:
            thing.close()


def aggregate(config, members, results, reach_threshold, pressure_thresholds=PRESSURE_THRESHOLDS,
              percentiles=PERCENTILES):
    """The maps and the member table of an ensemble from its members' results, in member order.

    Parameters
    ----------
    config : dict
        The run configuration (its DEM gives the grid and coordinates).
    members : list of dict
        Parameter sets, one per member.
    results : list of dict
        :func:`run_member`'s results, in the order of ``members``.
    reach_threshold : float
        Peak thickness (m) from which a node counts as reached.
    pressure_thresholds : sequence of float
        Peak pressures (kPa) whose exceedance is mapped.
    percentiles : sequence of float
        Percentiles (%) of peak depth and speed.

    Returns
    -------
    xarray.Dataset
        On (y, x), the DEM's node coordinates (m): ``reach_probability``
        (fraction of the members that succeeded whose peak thickness reached
        ``reach_threshold``), ``pressure_exceedance_probability``
        (pressure_threshold, y, x), ``max_flow_depth_percentile`` and
        ``max_speed_percentile`` (percentile, y, x), ``topographic__elevation``;
        on ``member``: each varied parameter, ``error`` (empty when the member
        ran), ``stop_reason`` and the figures (runout length, travel angle,
        reached area, volumes, volume balance error, times). CF attributes;
        ``run_configuration`` holds the run configuration as TOML.
    """
    tally = _Tally(len(members), reach_threshold, pressure_thresholds, percentiles)
    for index, result in enumerate(results):
        tally.add(index, result)
    return _dataset(config, members, tally)


class _Tally:
    """What the maps take of each member's peak fields, taken as the results arrive; the fields are then dropped.

    Counts of reached nodes and of nodes above each pressure are integers (their
    sum is the same in any order); the peak depth and speed that the
    percentiles need are kept in rows indexed by member (none without
    percentiles: 16 bytes per node and member otherwise).
    """

    def __init__(self, n_members, reach_threshold, pressure_thresholds, percentiles):
        self.results = [None] * n_members
        self.reach_threshold = float(reach_threshold)
        self.pressure_thresholds = [float(p) for p in pressure_thresholds]
        self.percentiles = [float(q) for q in percentiles]
        self.reached = self.above = self.depth = self.speed = None

    def add(self, index, result):
        result = dict(result)
        if result["error"] is None:
            depth, speed, pressure = (result.pop(k) for k in ("max_flow_depth", "max_speed", "max_pressure"))
            if self.reached is None:
                n = depth.size
                self.reached = np.zeros(n, dtype=np.int64)
                self.above = np.zeros((len(self.pressure_thresholds), n), dtype=np.int64)
                if self.percentiles:
                    self.depth = np.full((len(self.results), n), np.nan)
                    self.speed = np.full((len(self.results), n), np.nan)
            reached = depth >= self.reach_threshold
            self.reached += reached
            for k, p in enumerate(self.pressure_thresholds):  # only where reached, as runout's pressure area
                self.above[k] += (pressure >= 1e3 * p) & reached
            if self.depth is not None:
                self.depth[index] = depth
                self.speed[index] = speed
        self.results[index] = result

    @property
    def done(self):
        return sum(r is not None for r in self.results)

    @property
    def failed(self):
        return sum(r is not None and r["error"] is not None for r in self.results)


def _dataset(config, members, tally):
    """The ensemble's Dataset from its tally (see :func:`aggregate`)."""
    import xarray as xr

    from . import io
    from .config import dump_config
    from .io.recorder import CF_VERSION

    not_run = sum(r is None for r in tally.results)  # an ensemble stopped by a signal: members never finished
    results = [{"error": None, "stop_reason": "not_run"} if r is None else r for r in tally.results]
    reach_threshold, pressure_thresholds, percentiles = tally.reach_threshold, tally.pressure_thresholds, \
        tally.percentiles
    dem = config["dem"]
    grid = io.load_dem(dem["path"], boundaries=dem["boundaries"], nodata_boundaries=dem["nodata_boundaries"])
    shape = grid.shape
    ok = [i for i, r in enumerate(results) if r["error"] is None and r["stop_reason"] != "not_run"]
    if not ok:
        raise ValueError(f"members: every member failed; the first ({_plain_parameters(members[0])}): "
                         f"{results[0]['error']}")
    n_ok = len(ok)
    reach_p = tally.reached / n_ok
    pressure_p = tally.above / n_ok
    if percentiles:
        depth_q = np.percentile(tally.depth[ok], percentiles, axis=0)
        speed_q = np.percentile(tally.speed[ok], percentiles, axis=0)

    n_cols = shape[1]
    x = grid.x_of_node[:n_cols].copy()
    y = grid.y_of_node[::n_cols].copy()
    crs = io.get_crs_wkt(grid)
    mapped = {"grid_mapping": "crs"} if crs is not None else {}

    def field(values):
        return np.asarray(values).reshape(values.shape[:-1] + shape)

    data = {
        "reach_probability": (("y", "x"), field(reach_p), {
            "units": "1", "long_name": f"fraction of the {n_ok} members run whose peak thickness reached "
                                       f"{reach_threshold:g} m",
            **mapped}),
        "pressure_exceedance_probability": (("pressure_threshold", "y", "x"), field(pressure_p), {
            "units": "1", "long_name": "fraction of members whose peak dynamic pressure reached the threshold "
                                       "where the flow was reached", **mapped}),
        TOPOGRAPHY: (("y", "x"), grid.at_node[TOPOGRAPHY].reshape(shape).copy(), {
            "units": "m", "long_name": "land surface topographic elevation", "standard_name": "surface_altitude",
            **mapped}),
        "node_status": (("y", "x"), np.asarray(grid.status_at_node).reshape(shape).astype(np.int8), {
            "long_name": "Landlab node status", "flag_values": np.array([0, 1, 2, 3, 4], dtype=np.int8),
            "flag_meanings": "core fixed_value fixed_gradient looped closed"}),
    }
    if percentiles:
        data["max_flow_depth_percentile"] = (("percentile", "y", "x"), field(depth_q), {
            "units": "m", "long_name": "percentile over members of the peak bed-normal flow thickness", **mapped})
        data["max_speed_percentile"] = (("percentile", "y", "x"), field(speed_q), {
            "units": "m s-1", "long_name": "percentile over members of the peak flow speed", **mapped})
    physics_units = _physics_units()
    for key in members[0]:
        values = [m[key] for m in members]
        units = "m" if key == RELEASE_THICKNESS else physics_units.get(key)
        attrs = {"long_name": f"member parameter {key}" + (" (release.thickness)" if key == RELEASE_THICKNESS else "")}
        if units is not None:
            attrs["units"] = units
        data[f"parameter_{key}"] = ("member", np.array(values), attrs)
    data["error"] = ("member", np.array([r["error"] or "" for r in results], dtype=object),
                     {"long_name": "why the member failed (empty when it ran)"})
    data["stop_reason"] = ("member", np.array([r.get("stop_reason", "") for r in results], dtype=object),
                           {"long_name": "why the member's run ended: stopped, kinetic_energy or max_time "
                                            "(not_run: the ensemble was stopped before it finished)"})
    for key, (units, long_name) in _MEMBER_FIGURES.items():
        if key == "substeps":
            values = np.array([r.get(key, -1) for r in results], dtype=np.int64)
        else:
            values = np.array([float(r.get(key, math.nan)) for r in results])
        data[key] = ("member", values, {"units": units, "long_name": long_name})
    coords = {
        "x": ("x", x, {"units": "m", "axis": "X", "long_name": "x coordinate of node (cell centre)",
                       "standard_name": "projection_x_coordinate"}),
        "y": ("y", y, {"units": "m", "axis": "Y", "long_name": "y coordinate of node (cell centre)",
                       "standard_name": "projection_y_coordinate"}),
        "member": ("member", np.arange(len(members)), {"long_name": "member index"}),
        "pressure_threshold": ("pressure_threshold", np.array(pressure_thresholds, dtype=float),
                               {"units": "kPa", "long_name": "peak dynamic pressure threshold"}),
    }
    if percentiles:
        coords["percentile"] = ("percentile", np.array(percentiles, dtype=float),
                                {"units": "%", "long_name": "percentile"})
    if crs is not None:
        data["crs"] = ((), np.int32(0), {"crs_wkt": crs, "spatial_ref": crs})
    attrs = {
        "Conventions": CF_VERSION,
        "title": "landlab_avalanche ensemble",
        "source": "landlab_avalanche AvalancheFlow, landlab_avalanche.ensemble",
        "dem": dem["path"],
        "members": len(members),
        "members_failed": len(members) - n_ok - not_run,
        "members_not_run": not_run,  # > 0: the ensemble was stopped (stopped_by); the maps hold members_in_maps
        "members_in_maps": n_ok,
        "reach_threshold": float(reach_threshold),
        "run_configuration": dump_config(config),  # TOML: with the member table, what repeats the ensemble
        "dx": float(grid.dx),
        "dy": float(grid.dy),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _physics_units():
    """UDUNITS units of the physics keywords that have units (:mod:`landlab_avalanche.parameters`)."""
    return {name: p.units for name, p in PARAMETERS.items() if p.units is not None}


def write_netcdf(ds, path):
    """Write an ensemble Dataset to netCDF4 (maps compressed); returns the path.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`run_ensemble`.
    path : str or path-like
        The file to write (its directory is made if needed).
    """
    encoding = {name: {"zlib": True, "complevel": 4} for name, var in ds.data_vars.items() if var.ndim >= 2}
    for name in ("error", "stop_reason"):
        if name in ds:
            encoding[name] = {"dtype": str}
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    ds.to_netcdf(path, engine="netcdf4", format="NETCDF4", encoding=encoding)
    return path


def plot_probability(ds, path=None, pressure_threshold=None, title=None):
    """Map the reach probability (or a pressure exceedance probability) of an ensemble over a hillshade.

    Parameters
    ----------
    ds : xarray.Dataset
        An ensemble Dataset (:func:`run_ensemble`).
    path : str, optional
        PNG to write; None returns the figure.
    pressure_threshold : float, optional
        Map the probability of peak pressure above this threshold (kPa, one of
        ``ds.pressure_threshold``) instead of the reach probability.
    title : str, optional
        Title of the map (default: what is mapped and the number of members).

    Returns
    -------
    matplotlib.figure.Figure or None
    """
    import matplotlib.pyplot as plt

    from .plot import draw_hillshade, show_or_save

    if pressure_threshold is None:
        p = ds["reach_probability"].values
        what = f"Probability of being reached (peak thickness >= {ds.attrs['reach_threshold']:g} m)"
    else:
        thresholds = ds["pressure_threshold"].values
        match = np.flatnonzero(np.isclose(thresholds, float(pressure_threshold)))
        if not match.size:
            raise ValueError(f"pressure_threshold: {pressure_threshold!r} kPa is not mapped; the thresholds are "
                             f"{', '.join(f'{t:g}' for t in thresholds)} kPa")
        p = ds["pressure_exceedance_probability"].values[match[0]]
        what = f"Probability of peak pressure >= {thresholds[match[0]]:g} kPa"
    x, y = ds["x"].values, ds["y"].values
    dx, dy = float(ds.attrs["dx"]), float(ds.attrs["dy"])
    extent = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2)
    closed = ds["node_status"].values == 4 if "node_status" in ds else None
    ok = int(ds.attrs.get("members_in_maps", int(ds.attrs["members"]) - int(ds.attrs["members_failed"])))
    width = 9.0  # the map takes about 7 in of it, the colour bar the rest
    height = max(3.0, min(10.0, 7.0 * (extent[3] - extent[2]) / (extent[1] - extent[0]) + 0.9))
    fig, ax = plt.subplots(figsize=(width, height), layout="constrained")
    draw_hillshade(ax, ds[TOPOGRAPHY].values, closed, dx, dy, extent)
    shown = np.ma.masked_less_equal(p, 0.0)
    image = ax.imshow(shown, origin="lower", extent=extent, cmap="YlOrRd", vmin=0.0, vmax=1.0, alpha=0.85,
                      interpolation="nearest")
    if np.any(p > 0.0) and np.ptp(p) > 0.0:
        xx, yy = np.meshgrid(x, y)
        lines = ax.contour(xx, yy, p, levels=[0.1, 0.5, 0.9], colors="k", linewidths=0.7)
        ax.clabel(lines, fmt="%.1f", fontsize=7)
    fig.colorbar(image, ax=ax, label="probability (-)", shrink=0.9)
    ax.set_title(title or f"{what}, {ok} members")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    return show_or_save(fig, path)
