import importlib.util
import os

import pytest

import machdyn


def pytest_collection_modifyitems(config, items):
    """Tests marked ``nastran`` need pyNastran, the ``nastran`` extra (it holds numpy below
    2, so the default install has none): they skip without it, saying what to install."""
    if importlib.util.find_spec("pyNastran") is not None:
        return
    skip = pytest.mark.skip(reason="needs pyNastran: pip install 'machdyn[nastran]'")
    for item in items:
        if "nastran" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session", autouse=True)
def reduction_cache(tmp_path_factory):
    """Reduced FE bodies are cached in a folder of this test session (not the user's)."""
    folder = tmp_path_factory.mktemp("machdyn-cache")
    old = os.environ.get("MACHDYN_CACHE")
    os.environ["MACHDYN_CACHE"] = str(folder)
    yield folder
    if old is None:
        os.environ.pop("MACHDYN_CACHE", None)
    else:
        os.environ["MACHDYN_CACHE"] = old


@pytest.fixture(scope="session")
def gantry():
    return machdyn.load(machdyn.example_path("gantry_zhang2015"))


@pytest.fixture(scope="session")
def cantilever():
    return machdyn.load(machdyn.example_path("cantilever"))


@pytest.fixture(scope="session")
def column():
    return machdyn.load(machdyn.example_path("column_modalbody"))
