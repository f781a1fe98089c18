"""Figures drawn with matplotlib's object API (never pyplot state, never ``show``):
``follow`` for path-following runs, ``planning`` for planned paths."""
