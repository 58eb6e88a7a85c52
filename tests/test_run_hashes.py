"""The identity of every run of every preset is pinned: its config hash (the run file's
config_hash, which its checkpoints and the analysis check), its packing's geometry hash, and the
parameters Snakemake tracks for it (physics_params, the geometry). A change to the code or the
configuration that moved any of them would make a finished campaign run look foreign, or make
Snakemake rerun it. tests/data/run_hashes.json was written from the code before the health
thresholds existed; a run starting from another run's frame adds its source's hash, step and
time to its configuration, which are left out here (they exist only once the source ran)."""
import hashlib
import json
from pathlib import Path

import pytest
import yaml

from chuteflow.config import geometry_from_dict, run_from_dict
from chuteflow.engine.run import _full_config, run_hashes
from presets_expand import REPO, expand_preset

PINS = json.loads((Path(__file__).parent / "data" / "run_hashes.json").read_text())
PRESETS = sorted(yaml.safe_load((REPO / "config.yaml").read_text())["presets"])


class _Packing:  # what _full_config reads of a packing
    def __init__(self, geometry):
        self.geometry = geometry


def test_every_preset_is_pinned():
    assert sorted(PINS) == PRESETS


@pytest.mark.parametrize("preset", PRESETS)
def test_the_hashes_and_tracked_parameters_of_every_run_are_unchanged(preset):
    ns = expand_preset(preset)
    pins = PINS[preset]
    assert sorted(ns["RUNS"]) == sorted(pins)
    for rid, r in ns["RUNS"].items():
        params = ns["physics_params"](rid)
        # what workflow/scripts/simulate.py builds from the tracked parameters
        cfg = dict(params, checkpoint_every=ns["io_params"](rid).checkpoint_every)
        cfg["solver"] = dict(cfg["solver"], threads=1)
        geom = geometry_from_dict(ns["GEOMETRIES"][r["geometry"]])
        config, _ = run_hashes(_full_config(run_from_dict(cfg), _Packing(geom)))
        want = pins[rid]
        assert config == want["config_hash"], (preset, rid)
        assert geom.hash() == want["packing_hash"], (preset, rid)
        assert hashlib.sha256(repr(params).encode()).hexdigest() == want["params_sha256"], rid
        assert (hashlib.sha256(repr(ns["GEOMETRIES"][r["geometry"]]).encode()).hexdigest()
                == want["geometry_params_sha256"]), rid
