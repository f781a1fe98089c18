"""Settings: what a user may set, with its unit, range and source (``scenario``: the vehicle,
waves, guidance, control and run; ``planner``: the path planner; ``limits``: the ranges)."""
