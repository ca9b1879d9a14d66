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
#: The deposit in a Recorder's dataset: the thickness at the last record (m).
DEPOSIT_DEPTH = "avalanche__deposit_depth"
#: Soil thickness (m), which the coupling components release and deposit.
SOIL_DEPTH = "soil__depth"

#: The peak fields, in the order the maps and rasters list them.
PEAK_FIELDS = (MAX_FLOW_DEPTH, MAX_SPEED, MAX_PRESSURE, ARRIVAL_TIME)
