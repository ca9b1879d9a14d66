"""Names of the node fields the package reads and writes: the one place that spells them."""

#: Land surface elevation (m), read from the grid (Landlab's standard name).
TOPOGRAPHY = "topographic__elevation"
#: Bed inclination beta (rad), written by AvalancheFlow.
SLOPE_ANGLE = "topographic__slope_angle"
#: Bed-normal thickness of the flowing mass (m): the release goes here.
FLOW_DEPTH = "avalanche__flow_depth"
#: Depth-averaged bed-parallel velocity, its grid x and y components (m/s).
X_VELOCITY = "avalanche__x_velocity"
Y_VELOCITY = "avalanche__y_velocity"
#: Magnitude of that velocity (m/s).
SPEED = "avalanche__speed"
#: Peaks since creation or reset: thickness (m), speed (m/s), dynamic pressure (Pa), first arrival (s).
MAX_FLOW_DEPTH = "avalanche__max_flow_depth"
MAX_SPEED = "avalanche__max_speed"
MAX_PRESSURE = "avalanche__max_pressure"
ARRIVAL_TIME = "avalanche__arrival_time"
#: Bed-normal thickness of erodible bed material (m), used with entrainment.
ERODIBLE_DEPTH = "avalanche__erodible_depth"
#: Bed-normal thickness of the snow that resistance areas (forest) detrained from the flow (m): deposit.
DETRAINED_DEPTH = "avalanche__detrained_depth"
#: The deposit in a Recorder's dataset: the thickness at the last record, with the detrained deposit (m).
DEPOSIT_DEPTH = "avalanche__deposit_depth"
#: Soil thickness (m), which the coupling components release and deposit.
SOIL_DEPTH = "soil__depth"

#: The peak fields, in the order the maps and rasters list them.
PEAK_FIELDS = (MAX_FLOW_DEPTH, MAX_SPEED, MAX_PRESSURE, ARRIVAL_TIME)


def node_field(intent, units, doc, optional=False):
    """A component's ``_info`` entry (Landlab's description of a field it uses) for a float field at nodes.

    Parameters
    ----------
    intent : {"in", "out", "inout"}
        Whether the component reads the field, writes it, or both.
    units : str
        Its units.
    doc : str
        What it holds.
    optional : bool, optional
        Whether the component runs without it.

    Examples
    --------
    >>> from landlab_avalanche.fields import node_field
    >>> node_field("in", "m", "Land surface topographic elevation")
    {'dtype': <class 'float'>, 'intent': 'in', 'optional': False, 'units': 'm', 'mapping': 'node', 'doc': 'Land surface topographic elevation'}
    """
    return {"dtype": float, "intent": intent, "optional": optional, "units": units, "mapping": "node", "doc": doc}
