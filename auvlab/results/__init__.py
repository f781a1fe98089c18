"""Results: the ``Trajectory`` of a run with its signal units, the tracking ``metrics``, and
the atomic writers (``io``)."""
