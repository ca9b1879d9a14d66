"""Every surface that shows a parameter says what the parameter table (landlab_avalanche.parameters) says.

The surfaces: AvalancheFlow's signature, checks and docstring; the options of
``landlab-avalanche run`` and their help; the run file's ``[physics]`` defaults
and the ``init`` template; the ensemble's ``[vary]`` keys and netCDF units; the
friction and earth-pressure registries; the documentation's reference.  A
default, a unit or a range changed in one place only fails here.
"""
import inspect
import math
import re
import tomllib

import numpy as np
import pytest
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow, ensemble
from landlab_avalanche.cli import build_parser
from landlab_avalanche.config import EXAMPLE, check_config, physics_defaults
from landlab_avalanche.parameters import PARAMETERS, defaults, help_text, reference_markdown, short_units
from landlab_avalanche.physics.earth_pressure import EARTH_PRESSURE_LAWS
from landlab_avalanche.physics.friction import FRICTION_LAWS

NUMBERS = [p for p in PARAMETERS.values() if p.kind == "number"]


def test_the_signature_is_the_table_in_order_with_its_defaults():
    signature = inspect.signature(AvalancheFlow.__init__).parameters
    names = [n for n in signature if n not in ("self", "grid")]
    assert names == list(PARAMETERS)
    for name in names:
        assert signature[name].default == PARAMETERS[name].default, name
        assert type(signature[name].default) is type(PARAMETERS[name].default), name


def test_the_docstring_lists_every_keyword_with_its_units_and_default():
    doc = AvalancheFlow.__doc__
    section = doc[doc.index("Parameters\n"):doc.index("Examples\n")]
    listed = re.findall(r"^    (\w+) : ", section, flags=re.M)
    assert listed == ["grid", *PARAMETERS]
    entries = re.split(r"\n    (?=\w+ : )", section)
    for p in PARAMETERS.values():
        entry = next(e for e in entries if e.startswith(f"{p.name} : "))
        text = " ".join(entry.split())
        if p.kind == "number":
            units = "(-)" if p.units == "1" else f"({short_units(p.units)})"
            assert units in text and f"default {p.default:g}" in text, text
        elif p.kind == "choice":
            assert all(c in text for c in p.choices), text


def _grid():
    grid = RasterModelGrid((6, 6), xy_spacing=5.0)
    grid.add_zeros("topographic__elevation", at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    return grid


@pytest.mark.parametrize("p", NUMBERS, ids=[p.name for p in NUMBERS])
def test_the_component_refuses_what_the_table_does_not_allow_and_takes_its_bounds(p):
    # just outside each bound: refused, naming the parameter; just inside: taken
    outside = [p.lower, p.upper] if p.bounds == "()" else [p.lower] if p.bounds == "(]" else [-1e-9]
    if p.bounds == "(]":
        outside.append(p.upper * (1 + 1e-9))
    if p.upper == math.inf:
        outside = [v for v in outside if v != math.inf] + [math.inf]
    # a friction coefficient is read by its law only
    law = [name for name, law in FRICTION_LAWS.items() if p.name in [c[0] for c in law.coefficients]]
    extra = {"basal_friction": law[0]} if law else {}
    for value in outside:
        with pytest.raises(ValueError, match=rf"^{p.name}: "):
            AvalancheFlow(_grid(), **{p.name: value}, **extra)
    inside = p.default if p.default else 0.5 * (p.lower + min(p.upper, 1.0))
    if p.name == "cohesion":
        extra["stress_solve"] = "capped"
    AvalancheFlow(_grid(), **{p.name: inside}, **extra)


def test_the_run_options_are_the_table_with_its_help():
    parser = build_parser()
    run = next(a for a in parser._actions if a.dest == "command").choices["run"]
    group = next(g for g in run._action_groups if g.title.startswith("physics"))
    options = {a.dest: a for a in group._group_actions}
    assert set(options) == set(PARAMETERS)
    for name, action in options.items():
        p = PARAMETERS[name]
        assert action.help == help_text(name)
        if p.kind == "number":
            assert short_units(p.units) in action.help or p.units == "1"
            assert f"default {p.run_default:g}" in action.help
        if p.kind == "choice":
            assert tuple(action.choices) == p.choices


def test_the_run_file_takes_the_table_keys_with_the_run_defaults():
    assert physics_defaults() == defaults(run=True)
    assert defaults(run=True)["thin_layer"] == 0.01 and defaults(run=True)["basal_friction_angle"] == 30.0
    # a value out of the table's range is refused by the run file's check, naming physics.key
    for p in NUMBERS:
        with pytest.raises(ValueError, match=rf"^physics\.{p.name}: "):
            check_config({"dem": {"path": __file__},
                          "physics": {p.name: -1.0 if p.lower == 0.0 and p.bounds[0] == "[" else p.lower}})


def test_the_init_template_comments_carry_the_table_units():
    physics = EXAMPLE[EXAMPLE.index("[physics]"):EXAMPLE.index("[bed]")]
    lines = [line.lstrip("# ") for line in physics.splitlines()[2:] if " = " in line]
    assert lines
    for line in lines:
        key = line.split(" = ")[0]
        p = PARAMETERS[key]
        comment = line.split("  # ", 1)[1]
        if p.kind == "number":
            assert comment.startswith(short_units(p.units) + ";"), line
        assert p.meaning in comment, line
    values = tomllib.loads(EXAMPLE)["physics"]
    assert set(values) <= set(PARAMETERS)


def test_the_ensemble_varies_table_keys_and_labels_them_in_udunits():
    units = ensemble._physics_units()
    assert units == {n: p.units for n, p in PARAMETERS.items() if p.units is not None}
    assert units["entrainment_coefficient"] == "1"  # dimensionless: the bed erodes at k_e |u| (m/s)
    config = {"physics": physics_defaults(), "release": {"raster": None}}
    members = ensemble.members_of({"voellmy_mu": [0.1, 0.2], "curvature": [True, False]}, config)
    assert len(members) == 4
    with pytest.raises(ValueError, match="vary.voellmy_muu: unknown parameter; did you mean voellmy_mu"):
        ensemble.members_of({"voellmy_muu": [0.1]}, config)


def test_the_registries_name_table_keywords_only():
    for law in FRICTION_LAWS.values():
        for coefficient in law.coefficients:
            assert coefficient[0] in PARAMETERS
    for law in EARTH_PRESSURE_LAWS.values():
        assert set(law.keywords) <= set(PARAMETERS)
    assert PARAMETERS["basal_friction"].choices == tuple(FRICTION_LAWS)
    assert PARAMETERS["earth_pressure"].choices == tuple(EARTH_PRESSURE_LAWS)


def test_the_reference_lists_every_keyword_once():
    text = reference_markdown()
    for p in PARAMETERS.values():
        rows = [line for line in text.splitlines() if line.startswith(f"| `{p.name}` |")]
        assert len(rows) == 1, p.name
        assert (p.units or "") in rows[0] and p.allowed in rows[0]
    assert np.all([f"- `{p.name}`: {p.meaning}" in text for p in PARAMETERS.values()])


def test_the_run_file_reference_lists_every_key_of_the_template():
    from landlab_avalanche.config import run_file_markdown

    text, table = run_file_markdown(), None
    for line in EXAMPLE.splitlines():
        heading = re.match(r"^\[(\w+)\]", line)
        key = re.match(r"^(?:# )?(\w+) = ", line)
        if heading:
            table = heading.group(1)
            assert table == "physics" or f"### `[{table}]`" in text, table
        elif key and table != "physics":
            assert f"| `{key.group(1)}` |" in text, (table, key.group(1))
