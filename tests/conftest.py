"""Shared test setup: exercise progress goes to a temporary folder, never the user's."""

import pytest


@pytest.fixture(autouse=True)
def _isolated_progress(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("AUVLAB_DATA_DIR", str(tmp_path_factory.mktemp("auvlab_data")))
    monkeypatch.setenv("AUVLAB_HEADLESS", "1")
    from auvlab.teaching import store

    store._MEMORY.clear()
    yield
    store._MEMORY.clear()
