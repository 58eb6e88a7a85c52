"""The runs of a preset as the workflow expands them (workflow/rules/common.smk), without
running Snakemake: the file's Python part is executed with the preset selected, the schema
validation and the Snakemake-only statements left out."""
import sys
import types
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


def expand_preset(preset: str, config_path=REPO / "config.yaml") -> dict:
    """The namespace of common.smk for ``preset`` (RUNS, GEOMETRIES, physics_params, ...)."""
    text = (REPO / "workflow/rules/common.smk").read_text()
    text = text.split("\nwildcard_constraints:")[0]
    text = text.replace("from snakemake.utils import validate",
                        "validate = lambda *a, **k: None")
    config = yaml.safe_load(Path(config_path).read_text())
    config["preset"] = preset
    ns = {"config": config, "__name__": "common_smk",
          "workflow": types.SimpleNamespace(basedir=str(REPO), dryrun=False)}
    argv = sys.argv
    sys.argv = [argv[0]]  # common.smk reads -n from the command line
    try:
        exec(compile(text, str(REPO / "workflow/rules/common.smk"), "exec"), ns)
    finally:
        sys.argv = argv
    return ns
