# Configuration: schema validation, the selected preset, the run table.
#
# Everything here runs when the Snakefile is parsed, so a bad value stops the workflow before any
# job, with a message naming the key (schema path, then chuteflow.config's own checks).
import copy
import math
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from chuteflow.config import ConfigError, geometry_from_dict, run_from_dict


def _schema_error(exc):
    """The jsonschema message with the path of the offending key, e.g. presets.smoke.run.n_steps."""
    cause = exc
    while cause is not None and not hasattr(cause, "absolute_path"):
        cause = cause.__cause__ or cause.__context__
    if cause is not None:
        where = ".".join(str(p) for p in cause.absolute_path) or "<top level>"
        return f"invalid config value at '{where}': {cause.message}"
    return str(exc)


try:
    validate(config, "../schemas/config.schema.yaml")
except WorkflowError as exc:
    raise WorkflowError(_schema_error(exc)) from None

if config["preset"] not in config["presets"]:
    raise WorkflowError(
        f"invalid config value at 'preset': {config['preset']!r} is not a preset "
        f"(known: {', '.join(sorted(config['presets']))})"
    )

PRESET = config["preset"]
P = config["presets"][PRESET]
RESULTS = f"{config.get('results_dir', 'results').rstrip('/')}/{PRESET}"
ANALYSIS = P["analysis"]
FITS = P["fits"]
CUTOFFS = [float(c) for c in ANALYSIS.get("cutoffs", [0.01, 0.007, 0.005])]


def _chuteflow_check(where, build, data):
    try:
        return build(data)
    except ConfigError as exc:
        raise WorkflowError(f"invalid config value in '{where}': {exc}") from None


# --- geometries: one packing each ----------------------------------------------------------------
GEOMETRIES = {
    name: _chuteflow_check(f"presets.{PRESET}.geometries.{name}", geometry_from_dict, g).to_dict()
    for name, g in P["geometries"].items()
}


# --- runs: the campaign blocks, expanded --------------------------------------------------------
def run_id(theta, bog, e, geometry):
    """theta20.0_bog15_e0.00, with _<geometry> appended for geometries other than `main`."""
    rid = f"theta{theta:.1f}_bog{bog:g}_e{e:.2f}"
    return rid if geometry == "main" else f"{rid}_{geometry}"


def _expand_campaign():
    runs = {}
    for k, block in enumerate(P["campaign"]):
        where = f"presets.{PRESET}.campaign.{k}"
        geo = block["geometry"]
        if geo not in GEOMETRIES:
            raise WorkflowError(
                f"invalid config value at '{where}.geometry': {geo!r} is not a geometry of the "
                f"preset (known: {', '.join(sorted(GEOMETRIES))})"
            )
        for theta in block["theta_deg"]:
            for bog in block["bog"]:
                for e in block.get("e", [0.0]):
                    rid = run_id(float(theta), float(bog), float(e), geo)
                    if rid in runs:
                        raise WorkflowError(f"invalid config value at '{where}': run {rid} twice")
                    cfg = copy.deepcopy(P["run"])
                    cfg["theta_deg"] = float(theta)
                    contact = cfg.setdefault("contact", {})
                    contact.update(bog=float(bog), e_n=float(e), e_t=float(e))
                    cfg = _chuteflow_check(f"presets.{PRESET}.run", run_from_dict, cfg).to_dict()
                    runs[rid] = dict(run_id=rid, geometry=geo, theta_deg=float(theta),
                                     bog=float(bog), e=float(e), run=cfg)
    return runs


RUNS = _expand_campaign()
RUN_IDS = sorted(RUNS)
CAMPAIGN_IDS = [r for r in RUN_IDS if RUNS[r]["geometry"] == "main"]
RESTITUTION_IDS = [r for r in RUN_IDS if RUNS[r]["geometry"] != "main"]

# The tables of one run (rule analyse). Every run gets all of them; a run that is not analysed
# (regime not in analysis.regimes, or a window too short) gets its scalar row with the regime, the
# reason and NaN measurements, and header-only profile / correlation / PDF tables.
RUN_TABLES = ["scalars", "profiles", "correlation", "eta_pdf", "timeseries", "snapshot"]


def run_dir(rid):
    return f"{RESULTS}/runs/{rid}"


def threads_of(rid):
    return int(RUNS[rid]["run"]["solver"]["threads"])


def src_file(rel):
    """Absolute path of a file of the repository next to the Snakefile (code inputs)."""
    return str(Path(workflow.basedir) / rel)



# --- figures: number -> (module of chuteflow.figures, {input name: path(s)}, {plot options})
T = f"{RESULTS}/tables"
F = f"{RESULTS}/fits"
PROFILES = expand(f"{RESULTS}/runs/{{rid}}/run_profiles.csv", rid=CAMPAIGN_IDS)
RUN = P["run"]

# number -> (module, {input name: path(s)}, {plot options})
FIGURES = {
    "01": ("fig01_contact_laws", {},
           dict(mu=RUN["contact"].get("mu", 0.2), k_r=RUN["contact"].get("k_r", 5e-4))),
    "02": ("fig02_packing", {"packing": f"{T}/packing_main.csv"}, {}),
    "03": ("fig03_phase_diagram",
           {"phase": f"{T}/phase_diagram.csv", "runs": f"{T}/runs.csv", "profiles": PROFILES}, {}),
    "04": ("fig04_plug", {"runs": f"{T}/runs.csv", "profiles": PROFILES},
           dict(cutoff=CUTOFFS[0])),
    "09": ("fig09_mu_of_I",
           {"runs": f"{T}/runs.csv", "profiles": PROFILES, "fits": f"{F}/global_fits.csv"}, {}),
    "10": ("fig10_bog0_profiles",
           {"runs": f"{T}/runs.csv", "profiles": PROFILES, "fits": f"{F}/global_fits.csv"}, {}),
    "14": ("fig14_coordination", {"runs": f"{T}/runs.csv"}, {}),
    "15": ("fig15_slip", {"runs": f"{T}/runs.csv"}, {}),
    "16": ("fig16_slip_length", {"runs": f"{T}/runs.csv", "fits": f"{F}/global_fits.csv"},
           dict(gdot_max=FITS.get("gdot_max", 1.6))),
    "19": ("fig19_restitution",
           {"runs": f"{T}/runs.csv",
            "timeseries": expand(f"{RESULTS}/runs/{{rid}}/run_timeseries.csv", rid=RESTITUTION_IDS),
            "profiles": expand(f"{RESULTS}/runs/{{rid}}/run_profiles.csv", rid=RESTITUTION_IDS)},
           {}),
}
FIGURE_CODE = [src_file(f"src/chuteflow/figures/{m}.py") for m in ("style", "data")]


def figure_outputs(num, ext=("pdf", "png")):
    return [f"{RESULTS}/figures/fig{num}_{FIGURES[num][0].split('_', 1)[1]}.{e}" for e in ext]


wildcard_constraints:
    rid="theta[0-9.]+_bog[0-9.]+_e[0-9.]+(_[A-Za-z0-9]+)?",
    geometry="[A-Za-z0-9]+",
