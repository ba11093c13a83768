"""Fixtures of the facetoon binding's tests.

Run through ctest (python_pytest, see python/CMakeLists.txt), which sets
FACETOON_LIBRARY (the just-built libfacetoon.so), FT_CLI (the facetoon
command), FT_SAMPLE (data/astronaut.png) and FT_ABI_LAYOUT. By hand:
    FACETOON_LIBRARY=build/libfacetoon.so FT_CLI=build/facetoon \
        venv/bin/python -m pytest python/tests
"""
import os
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.dirname(os.path.dirname(HERE))


@pytest.fixture(scope="session")
def sample_path():
    path = os.environ.get("FT_SAMPLE") or os.path.join(TOP, "data", "astronaut.png")
    if not os.path.isfile(path):
        pytest.skip("the sample %s is absent (scripts/setup.sh extracts it)" % path)
    return path


@pytest.fixture(scope="session")
def sample(sample_path):
    import facetoon
    img = facetoon.load_image(sample_path)
    img.setflags(write=False)          # the binding must never write into its input
    return img


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("FT_CLI") or os.path.join(TOP, "build", "facetoon")
    if not os.access(path, os.X_OK):
        pytest.skip("the facetoon command %s is absent (build it first)" % path)
    return path


@pytest.fixture(scope="session")
def sample_landmarks(sample):
    import facetoon
    return facetoon.landmarks(sample)
