import pytest

from chuteflow.config import GeometryConfig
from chuteflow.engine.packing import make_packing, write_packing

# a tiny geometry: 60 free grains over a 8 d bottom (deposits in a few seconds)
TINY = dict(n_free=60, length_d=8.0, seed=7, deposit_max_steps=4000)


@pytest.fixture(scope="session")
def tiny_geometry():
    return GeometryConfig(**TINY)


@pytest.fixture(scope="session")
def tiny_packing(tiny_geometry):
    return make_packing(tiny_geometry)


@pytest.fixture(scope="session")
def tiny_packing_file(tiny_packing, tmp_path_factory):
    path = tmp_path_factory.mktemp("packing") / "packing.h5"
    write_packing(tiny_packing, path)
    return path
