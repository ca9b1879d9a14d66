"""The one table of AvalancheFlow's keywords: default, units, allowed values, per node or not, meaning.

Every surface that shows or checks a parameter takes it from here:
:class:`~landlab_avalanche.AvalancheFlow` (its checks and the Parameters
section of its docstring), the command line (the physics options of
``landlab-avalanche run`` and their help), the run file (the ``[physics]``
table's keys, kinds and defaults, and the ``init`` template's comments),
the ensemble (the ``[vary]`` keys and the units of its netCDF) and the
documentation's parameter reference (:func:`reference_markdown`).
``tests/test_parameters.py`` checks that no surface says otherwise.

Units are written in the UDUNITS spelling of CF metadata (``"degree"``,
``"kg m-3"``, ``"1"`` for a pure number); :func:`short_units` gives the
short form of messages and help (``"deg"``, ``"kg/m3"``, ``"(-)"``).

Examples
--------
>>> from landlab_avalanche.parameters import PARAMETERS, short_units
>>> p = PARAMETERS["density"]
>>> p.default, p.units, short_units(p.units)
(2000.0, 'kg m-3', 'kg/m3')
>>> PARAMETERS["basal_friction_angle"].run_default
30.0
>>> PARAMETERS["voellmy_mu"].per_node
True
"""
import math
from typing import NamedTuple

from .physics import EARTH_PRESSURE_MODELS, STRESS_SOLVES, YIELD_CRITERIA
from .physics.friction import FRICTION_LAWS

INF = math.inf


class Parameter(NamedTuple):
    """One keyword of :class:`~landlab_avalanche.AvalancheFlow`.

    ``kind`` is ``"number"`` (a real number in ``[lower, upper]``, each bound
    open or closed as ``bounds`` says: ``"()"``, ``"[)"``, ``"(]"``),
    ``"choice"`` (one of ``choices``) or ``"bool"``.  ``per_node``: also an
    array of one value per node or the name of a node field.  ``run_default``
    is the default of a run file and of ``landlab-avalanche run`` (the
    component's own ``default`` unless a run of a real path needs another),
    ``note`` why it differs (or, when it does not, where the default comes
    from); ``meaning`` is one line, ``details`` the rest
    of the docstring's entry.
    """

    name: str
    default: object
    kind: str
    units: str = None
    lower: float = None
    upper: float = None
    bounds: str = "()"
    choices: tuple = None
    per_node: bool = False
    meaning: str = ""
    run_default: object = None
    note: str = ""
    details: str = ""

    @property
    def allowed(self):
        """The allowed values in words: ``"(0, 90) deg"``, ``"one of a, b"``, ``"true or false"``."""
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        if self.kind == "bool":
            return "true or false"
        return f"{self.bounds[0]}{_num(self.lower)}, {_num(self.upper)}{self.bounds[1]} {short_units(self.units)}"


def _p(name, default, kind, units=None, lower=None, upper=None, bounds="()", choices=None, per_node=False,
       meaning="", run_default=None, note=""):
    return Parameter(name, default, kind, units, lower, upper, bounds, choices, per_node, meaning,
                     default if run_default is None else run_default, note, _DETAILS.get(name, ""))


#: The longer explanations of the docstring's entries (by keyword).
_DETAILS = {
    "yield_criterion": "See :mod:`landlab_avalanche.physics.yield_criteria`.",
    "earth_pressure": "See :data:`landlab_avalanche.physics.earth_pressure.EARTH_PRESSURE_LAWS`. From a yield criterion (the model of Fei et al. 2016), the classical Savage-Hutter "
                      "active/passive values, K = 1, or K = 0 (no lateral pressure).",
    "density": "Used for the dynamic pressure ``rho |u|^2`` and the kinetic energy.",
    "cfl": "The wave speed of a cell is ``|u| + sqrt(K g_z h)``: K = 1 when the stress is solved implicitly "
           "on the law's yield set (the default: only the explicit K = 1 flux stage is bound by the CFL "
           "condition), else the largest value the law can reach (its passive value), since an explicit K "
           "may switch from active to passive within one step.",
    "k_min": "K_x, K_y of the yield-criterion law are clipped to [k_min, k_max] (upsilon close to 1 makes "
             "the raw ratio unbounded); the yield set's eigenvalues are clipped likewise.",
    "peak_threshold": "Thin films (the margins of a flow and the numerically smeared tail it leaves) would "
                      "otherwise set the peak speed and pressure.",
    "basal_friction": "Coulomb with ``basal_friction_angle``; Voellmy ``tau_b = mu rho g_n h + rho g |u|^2 / xi "
                      "+ tau_0``; Pouliquen-Forterre mu(h, Fr) rising from tan(delta_1) to tan(delta_2) (see "
                      ":mod:`landlab_avalanche.physics.friction`).",
    "yield_stress": "Holds a layer thinner than tau_0 / (rho g (sin b - mu cos b)) at rest.",
    "pouliquen_length": "The h_stop scale: 0.65 mm for glass beads in the laboratory, metres for natural debris.",
    "curvature": "Adds the centrifugal load ``kappa |u|^2`` of bed curvature along the flow to the bed-normal "
                 "load g cos(beta) that friction acts on.",
    "entrainment_coefficient": "The flow erodes the bed-normal thickness ``avalanche__erodible_depth`` at the "
                               "rate ``k_e |u|`` (m/s), never more than is there; the entrained mass joins "
                               "the flow at rest (it takes momentum from the flow, none is created).",
    "cohesion": "upsilon becomes upsilon (1 + c cot(phi) / P) with the depth-averaged mean pressure "
                "P = rho g cos(beta) h / 2, capped at ``upsilon_max`` where P -> 0.  The implicit yield-set "
                "solve is cohesionless: a cohesion needs ``stress_solve=\"capped\"``.",
    "resistance_coefficient": "The drag ``tau_res = 0.5 rho c |u|^2`` acts with the basal friction, whatever "
                              "the law (:data:`landlab_avalanche.physics.friction.DRAG`); give it at the nodes "
                              "of a forest (an array or a node field) and 0 elsewhere.  c is dimensionless: a "
                              "drag coefficient times the trees' frontal area per unit bed area.",
    "detrainment_rate": "Where ``resistance_coefficient`` c > 0 and the flow moves (a mass at rest is already "
                        "deposit) no faster than ``detrainment_max_speed`` and no thicker than "
                        "``detrainment_max_thickness``, the bed-normal thickness ``detrainment_rate * c`` (m/s) "
                        "leaves the flow, never more than is there, with its momentum (the velocity is unchanged), "
                        "into the deposit field ``avalanche__detrained_depth``; its volume is "
                        "``volume_detrained``.  Feistl et al. (2014) model the rate as ``K / (rho |u|)`` with K in "
                        "Pa (AvaFrame's detK = 5 Pa: 5 mm/s at 5 m/s and 200 kg/m3); here it does not depend on "
                        "the speed below the threshold.",
    "detrainment_max_speed": "The default is AvaFrame com1DFA's forestVMin, the threshold of its detrainment "
                             "after Feistl et al. (2014).",
    "detrainment_max_thickness": "The default is AvaFrame com1DFA's forestThMin, the threshold of its "
                                 "detrainment after Feistl et al. (2014).",
    "stress_solve": "``\"implicit\"``: the associated law on the criterion's yield set (the criterion cut at "
                    "the lithostatic normal stress, eigenvalues clipped to [k_min, k_max]; "
                    ":mod:`landlab_avalanche.physics.yield_set`), its full in-plane stress tensor solved on "
                    "the faces in every Runge-Kutta stage (:mod:`landlab_avalanche.numerics.plastic`): "
                    "frame-indifferent, energy-safe, converging with the cells; gravity and basal friction "
                    "act inside each stage with the stress, so deposits stop exactly.  ``\"capped\"``: the "
                    "pointwise law K(strain rate), capped face by face (the earlier scheme, kept for "
                    "comparison and for cohesion).  Savage-Hutter is always capped (its K are per-axis "
                    "switches, not a yield set).",
}


#: The keywords in the order of AvalancheFlow's signature.
PARAMETERS = {p.name: p for p in (
    _p("internal_friction_angle", 35.0, "number", "degree", 0.0, 90.0,
       meaning="internal friction angle phi of the flowing material"),
    _p("basal_friction_angle", 25.0, "number", "degree", 0.0, 90.0, per_node=True,
       meaning="Coulomb basal friction angle delta, also the bed's friction at rest", run_default=30.0),
    _p("earth_pressure", "yield_criterion", "choice", choices=EARTH_PRESSURE_MODELS,
       meaning="law of the earth-pressure coefficients"),
    _p("yield_criterion", "matsuoka_nakai", "choice", choices=YIELD_CRITERIA,
       meaning="yield criterion of the earth-pressure law"),
    _p("density", 2000.0, "number", "kg m-3", 0.0, INF,
       meaning="bulk density rho of the flow: snow 200-400, rock and debris about 2000"),
    _p("g", 9.81, "number", "m s-2", 0.0, INF, meaning="gravitational acceleration"),
    _p("cfl", 0.4, "number", "1", 0.0, 0.5, bounds="(]", meaning="Courant number of the adaptive sub-steps"),
    _p("thin_layer", 1e-6, "number", "m", 0.0, INF,
       meaning="minimum flowing thickness h_min: thinner layers have no velocity and keep their mass",
       run_default=0.01,
       note="a run deposits layers thinner than 1 cm: with 1e-6 m a real 5 m DEM kept tens of thousands of "
            "films creeping after the deposit had formed"),
    _p("strain_rate_regularization", 1e-3, "number", "s-1", 0.0, INF,
       meaning="gamma_0, regularises the normalised strain rate of the capped law at rest"),
    _p("k_min", 0.05, "number", "1", 0.0, INF, meaning="smallest earth-pressure coefficient K of the yield criterion"),
    _p("k_max", 20.0, "number", "1", 0.0, INF, meaning="largest earth-pressure coefficient K of the yield criterion"),
    _p("peak_threshold", 0.01, "number", "m", 0.0, INF, bounds="[)",
       meaning="thickness from which speed, pressure and arrival count in the peak fields"),
    _p("basal_friction", "coulomb", "choice", choices=tuple(FRICTION_LAWS),
       meaning="basal friction law"),
    _p("voellmy_mu", 0.155, "number", "1", 0.0, INF, per_node=True, meaning="Voellmy dry-friction coefficient mu"),
    _p("voellmy_xi", 1000.0, "number", "m s-2", 0.0, INF, per_node=True,
       meaning="Voellmy turbulent-friction coefficient xi"),
    _p("yield_stress", 0.0, "number", "Pa", 0.0, INF, bounds="[)", per_node=True,
       meaning="Voellmy-Salm yield stress tau_0"),
    _p("pouliquen_delta1", 20.9, "number", "degree", 0.0, 90.0, per_node=True,
       meaning="Pouliquen-Forterre angle delta_1, the friction of thick slow flow"),
    _p("pouliquen_delta2", 32.76, "number", "degree", 0.0, 90.0, per_node=True,
       meaning="Pouliquen-Forterre angle delta_2, at least delta_1"),
    _p("pouliquen_beta", 0.136, "number", "1", 0.0, INF, per_node=True, meaning="Pouliquen-Forterre beta"),
    _p("pouliquen_length", 6.5e-4, "number", "m", 0.0, INF, per_node=True,
       meaning="Pouliquen-Forterre length L of the grains"),
    _p("curvature", False, "bool", meaning="centrifugal load of the bed's curvature in the basal friction"),
    _p("entrainment_coefficient", 0.0, "number", "1", 0.0, INF, bounds="[)", per_node=True,
       meaning="entrainment coefficient k_e: the bed erodes at k_e times the speed; needs the erodible depth, 0 turns it off"),
    _p("cohesion", 0.0, "number", "Pa", 0.0, INF, bounds="[)",
       meaning="cohesion of the yield criterion, only with stress_solve capped"),
    _p("upsilon_max", 0.95, "number", "1", 0.0, 1.0, bounds="(]",
       meaning="cap of the cohesive generalised friction coefficient upsilon"),
    _p("stress_solve", "implicit", "choice", choices=STRESS_SOLVES,
       meaning="how the yield criterion is solved: its yield set implicitly, or the pointwise law capped"),
    _p("resistance_coefficient", 0.0, "number", "1", 0.0, INF, bounds="[)", per_node=True,
       meaning="drag coefficient c of resistance areas (forest): an added basal stress of half rho c times the "
               "speed squared; 0: none"),
    _p("detrainment_rate", 0.0, "number", "m s-1", 0.0, INF, bounds="[)",
       meaning="detrainment rate of resistance areas: the bed-normal thickness of slow, thin flow they deposit per "
               "second and unit resistance_coefficient; 0: none"),
    _p("detrainment_max_speed", 6.0, "number", "m s-1", 0.0, INF,
       meaning="speed above which resistance areas detrain nothing",
       note="AvaFrame com1DFA's forestVMin, the speed below which its resistance areas detrain (Feistl et al. "
            "2014)"),
    _p("detrainment_max_thickness", 0.6, "number", "m", 0.0, INF,
       meaning="bed-normal flow thickness above which resistance areas detrain nothing",
       note="AvaFrame com1DFA's forestThMin, the flow thickness below which its resistance areas detrain "
            "(Feistl et al. 2014)"),
)}

_SHORT = {"degree": "deg", "kg m-3": "kg/m3", "m s-2": "m/s2", "s-1": "1/s", "1": "(-)", "m s-1": "m/s"}


def short_units(units):
    """The short form of UDUNITS ``units`` used in messages and help: ``"kg m-3"`` is ``"kg/m3"``, ``"1"`` is ``"(-)"``.

    Examples
    --------
    >>> from landlab_avalanche.parameters import short_units
    >>> short_units("m s-2"), short_units("degree"), short_units("m")
    ('m/s2', 'deg', 'm')
    """
    return _SHORT.get(units, units)


def _num(x):
    if x == INF:
        return "inf"
    return f"{x:g}"


def defaults(run=False):
    """{keyword: default} of every parameter; ``run``: the defaults of a run file and of ``landlab-avalanche run``.

    Examples
    --------
    >>> from landlab_avalanche.parameters import defaults
    >>> defaults()["thin_layer"], defaults(run=True)["thin_layer"]
    (1e-06, 0.01)
    """
    return {name: (p.run_default if run else p.default) for name, p in PARAMETERS.items()}


def out_of_range(p, value):
    """The one-line message of a number outside ``p``'s range, or None if ``value`` is allowed.

    ``value`` is a float; a NaN or an infinity is out of range.

    Examples
    --------
    >>> from landlab_avalanche.parameters import PARAMETERS, out_of_range
    >>> out_of_range(PARAMETERS["density"], -1.0)
    'density: must be finite and > 0 kg/m3 (got -1.0)'
    >>> out_of_range(PARAMETERS["cfl"], 0.6)
    'cfl: must lie in (0, 0.5] (got 0.6)'
    >>> out_of_range(PARAMETERS["cfl"], 0.5) is None
    True
    """
    low_ok = value >= p.lower if p.bounds[0] == "[" else value > p.lower
    high_ok = value <= p.upper if p.bounds[1] == "]" else value < p.upper
    if math.isfinite(value) and low_ok and high_ok:
        return None
    if p.upper == INF:
        bound = ">= 0" if p.bounds[0] == "[" else "> 0"
        if p.lower != 0.0:
            bound = f"{'>=' if p.bounds[0] == '[' else '>'} {_num(p.lower)}"
        return f"{p.name}: must be finite and {bound} {short_units(p.units)} (got {value})"
    if p.units == "degree" and p.bounds == "()":
        return f"{p.name}: must lie strictly between {_num(p.lower)} and {_num(p.upper)} deg (got {value})"
    return f"{p.name}: must lie in {p.bounds[0]}{_num(p.lower)}, {_num(p.upper)}{p.bounds[1]} (got {value})"


def check(name, value):
    """A scalar parameter checked against the table: a float (numbers), the string (choices) or the bool.

    Raises a one-line ValueError naming the parameter, the value and what is
    allowed.  Per-node values are checked by the component at core nodes.

    Examples
    --------
    >>> from landlab_avalanche.parameters import check
    >>> check("density", 300)
    300.0
    >>> check("basal_friction", "voellmy")
    'voellmy'
    >>> check("earth_pressure", "rankine")
    Traceback (most recent call last):
    ...
    ValueError: earth_pressure: unknown value 'rankine'; valid values are yield_criterion, savage_hutter, hydrostatic, none
    """
    from ._validation import as_number, show

    p = PARAMETERS[name]
    if p.kind == "choice":
        if not isinstance(value, str) or value not in p.choices:
            raise ValueError(f"{name}: unknown value {show(value)}; valid values are {', '.join(p.choices)}")
        return value
    if p.kind == "bool":
        import numpy as np

        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"{name}: must be True or False (got {show(value)})")
        return bool(value)
    value = as_number(name, value, short_units(p.units))
    message = out_of_range(p, value)
    if message:
        raise ValueError(message)
    return value


def help_text(name):
    """The help of the command-line option of a parameter: its meaning, units and run default.

    Examples
    --------
    >>> from landlab_avalanche.parameters import help_text
    >>> help_text("voellmy_xi")
    'Voellmy turbulent-friction coefficient xi (m/s2, default 1000)'
    """
    p = PARAMETERS[name]
    default = p.run_default
    if p.kind == "bool":
        shown = "on" if default else "off"
    elif p.kind == "choice":
        shown = default
    else:
        shown = f"{default:g}"
    units = "" if p.units in (None, "1") else f"{short_units(p.units)}, "
    return f"{p.meaning} ({units}default {shown})"


def given(name, attribute, convert=None):
    """A read-only property of the component: the parameter ``name`` as given, stored in ``attribute``.

    Its docstring is the table's meaning and units, written once here.
    """
    p = PARAMETERS[name]
    units = f" ({short_units(p.units)})" if p.kind == "number" else ""

    def get(self):
        value = getattr(self, attribute)
        return convert(value) if convert else value

    return property(get, doc=f"{_sentence(p.meaning)}{units}, as given to the constructor.")


def toml_value(value):
    """A parameter's value as TOML writes it (``0.01``, ``"coulomb"``, ``false``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(float(value))


def template_line(name, value=None, comment=True):
    """One line of the ``[physics]`` table of a run file: ``name = value  # units or choices; meaning``.

    Examples
    --------
    >>> from landlab_avalanche.parameters import template_line
    >>> template_line("density", 200.0)
    'density = 200.0  # kg/m3; bulk density rho of the flow: snow 200-400, rock and debris about 2000'
    >>> template_line("stress_solve")
    'stress_solve = "implicit"  # implicit or capped; how the yield criterion is solved: its yield set implicitly, or the pointwise law capped'
    """
    p = PARAMETERS[name]
    value = p.run_default if value is None else value
    line = f"{name} = {toml_value(value)}"
    if comment:
        what = {"number": short_units(p.units), "bool": "true or false",
                "choice": ", ".join(p.choices[:-1]) + " or " + p.choices[-1] if p.kind == "choice" else ""}[p.kind]
        line += f"  # {what}; {p.meaning}"
    return line


def _type(p):
    if p.kind == "choice":
        return "{" + ", ".join(f'"{c}"' for c in p.choices) + "}"
    if p.kind == "bool":
        return "bool"
    return "float, array_like or str" if p.per_node else "float"


def _sentence(text):
    """``text`` as the start of a sentence (a symbol such as gamma_0 keeps its case)."""
    return text if "_" in text.split(" ", 1)[0] else text[:1].upper() + text[1:]


def _range(p):
    """A number's range in words, without units: ``> 0``, ``>= 0`` or ``in (0, 90)``."""
    if p.upper == INF and p.lower == 0.0:
        return ">= 0" if p.bounds[0] == "[" else "> 0"
    return f"in {p.bounds[0]}{_num(p.lower)}, {_num(p.upper)}{p.bounds[1]}"


def docstring_entries(indent="    "):
    """The numpydoc entries of every keyword, for the Parameters section of AvalancheFlow's docstring.

    Each entry: the keyword and its type, then its meaning, units, allowed
    values and default (the component's), then the details.

    Examples
    --------
    >>> from landlab_avalanche.parameters import docstring_entries
    >>> print(docstring_entries("").splitlines()[0:2])
    ['internal_friction_angle : float, optional', '    Internal friction angle phi of the flowing material (deg), in (0, 90); default 35.']
    """
    import textwrap

    out = []
    for p in PARAMETERS.values():
        if p.kind == "number":
            units = short_units(p.units)
            text = f"{_sentence(p.meaning)} ({units[1:-1] if units == '(-)' else units}), {_range(p)}; default {p.default:g}."
        elif p.kind == "choice":
            text = f"{_sentence(p.meaning)}; default ``\"{p.default}\"``."
        else:
            text = f"{_sentence(p.meaning)}; default {p.default}."
        if p.per_node:
            text += " A scalar, an array of one value per node or the name of a node field."
        if p.details:
            text += " " + p.details
        out.append(f"{indent}{p.name} : {_type(p)}, optional")
        out.extend(textwrap.wrap(text, width=100, initial_indent=indent + "    ", subsequent_indent=indent + "    ",
                                 break_on_hyphens=False, break_long_words=False))
    return "\n".join(out)


def reference_markdown():
    """The parameter reference of the documentation, in Markdown (headings from level 2).

    One table of every keyword (default of the component and of a run,
    units, allowed values, per node), then what each means.
    """
    rows = ["| keyword | default | run default | units | allowed | per node |", "|---|---|---|---|---|---|"]
    for p in PARAMETERS.values():
        shown = [toml_value(v) if p.kind != "number" else f"{v:g}" for v in (p.default, p.run_default)]
        rows.append(f"| `{p.name}` | {shown[0]} | {shown[1]} | {p.units or ''} | {p.allowed} | "
                    f"{'yes' if p.per_node else ''} |")
    lines = [
        "## Keywords of AvalancheFlow",
        "",
        "Each keyword of `landlab_avalanche.AvalancheFlow` is also a key of a run file's `[physics]` table, an "
        "option of `landlab-avalanche run` (`--voellmy-mu 0.2`; the basal friction angle is `--friction-angle`) "
        "and a key an ensemble's `[vary]` table may vary. Units are in the UDUNITS spelling of the netCDF files "
        "(`1`: a pure number). A keyword marked *per node* also takes an array of one value per node or the "
        "name of a node field. The *run default* is that of a run file and of the command line.",
        "",
        *rows,
        "",
        "## What each keyword means",
        "",
    ]
    for p in PARAMETERS.values():
        text = f"- `{p.name}`: {p.meaning}."
        if p.note and p.run_default != p.default:
            text += f" Run default {p.run_default:g}: {p.note}."
        elif p.note:
            text += f" Default {p.default:g}: {p.note}."
        lines.append(text)
    return "\n".join(lines) + "\n"
