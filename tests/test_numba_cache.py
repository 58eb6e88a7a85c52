"""Numba kernels are cached on disk: a second process loads them instead of compiling."""
import json
import os
import subprocess
import sys

SCRIPT = r"""
import json
import numpy as np
from chuteflow.config import ContactLawConfig, SolverConfig
from chuteflow.engine import ContactDynamics, Scene
from chuteflow.engine.solver import advance
from chuteflow.engine.partition import build_neighbor_list
sc = Scene([0.01, 0.01], [0.0075, 0.0025], [0.0025, 0.0025], n_free=1, box_length=0.05)
ContactDynamics(sc, (0, -9.8), 2e-4, ContactLawConfig(), SolverConfig()).step(2)
print(json.dumps({f.__name__: [sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values())]
                  for f in (advance, build_neighbor_list)}))
"""


def _stats(env):
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_second_process_does_not_recompile():
    # this process is the first: it runs the kernels (compiling them into the cache, or loading
    # them if an earlier test or run did), then a second process with the same cache
    # directory must find every one of them there. (A cache of its own, as this test once had,
    # compiled the whole engine twice more: three minutes of the suite.)
    exec(compile(SCRIPT.replace("print(", "_ = ("), "<first process>", "exec"), {})
    second = _stats(dict(os.environ))
    assert second["advance"][0] >= 1  # loaded from the cache
    for name in second:
        assert second[name][1] == 0, name  # nothing compiled the second time
