"""Settings: what a user may set, each declared once with its unit, range, meaning and source.

``schema`` (the machinery: ``setting()``, validation, the generic mapping reader, the
walker ``iter_settings()``), ``vehicle`` (the REMUS 100 coefficients), ``scenario`` (the
closed loop's settings and the Scenario), ``planner`` (the path planner), ``toml_io``
(reading and writing TOML), ``budgets`` (the memory and time budgets that bound the work a
setting asks for), ``limits`` (named bounds and the FMU's range table, from the schema)."""
