"""Parameter validation: every bad value is refused with a message naming the key."""
import pytest

from chuteflow.config import ConfigError, GeometryConfig, geometry_from_dict, run_from_dict


def test_diameters_from_mean_and_ratio():
    g = GeometryConfig(d_mean=5e-3, size_ratio=1.5)
    assert g.d_max / g.d_min == pytest.approx(1.5)
    assert (g.d_min + g.d_max) / 2 == pytest.approx(5e-3)  # uniform in [d_min, d_max]


@pytest.mark.parametrize("data,key", [
    ({"theta_deg": "twenty"}, "theta_deg"),
    ({"n_steps": 10.5}, "n_steps"),
    ({"n_steps": True}, "n_steps"),
    ({"contact": {"mu": -0.1}}, "mu"),
    ({"contact": {"e_n": 1.5}}, "e_n"),
    ({"contact": {"friction_threshold": "cone"}}, "friction_threshold"),
    ({"solver": {"theta_mj": 0.3}}, "theta_mj"),
    ({"solver": {"theta": 1.0}}, "renamed 'theta_mj'"),
    ({"solver": {"tol": 0}}, "tol"),
    ({"solver": {"relaxation": 2.0}}, "relaxation"),
    ({"solver": {"max_iter": 10}}, "max_iter"),
    ({"solver": {"strips": 0}}, "strips"),
    ({"solver": {"strips": 2.5}}, "strips"),
    ({"regime": {"early_stop": "yes"}}, "early_stop"),
    ({"contact": 3}, "contact"),
])
def test_run_config_refuses(data, key):
    with pytest.raises(ConfigError, match=key):
        run_from_dict(data)


def test_geometry_refuses_unknown_and_bad_keys():
    with pytest.raises(ConfigError, match="grains"):
        geometry_from_dict({"grains": 10})
    with pytest.raises(ConfigError, match="size_ratio"):
        geometry_from_dict({"size_ratio": 0.5})


def test_hash_changes_with_any_parameter():
    a = run_from_dict({})
    assert a.hash() == run_from_dict({}).hash()
    assert a.hash() != run_from_dict({"contact": {"bog": 5.0}}).hash()
    assert a.hash() != run_from_dict({"solver": {"tol": 1e-5}}).hash()


# ---- the workflow's JSON schema and chuteflow.config check the same keys and ranges ----------
def _schema():
    from pathlib import Path

    import yaml
    root = Path(__file__).resolve().parents[1]
    return yaml.safe_load((root / "workflow" / "schemas" / "config.schema.yaml").read_text())


# keys a preset may not set, each for a reason: the campaign sets them per run (theta_deg, bog,
# e_n, e_t), or the workflow does (average_from_star: the preset's steady_window_start_star;
# end_star: the end of a block's window_star)
NOT_IN_SCHEMA = {"run": {"theta_deg"}, "contact": {"bog", "e_n", "e_t"},
                 "regime": {"average_from_star", "end_star"}}


def _sections():
    from dataclasses import fields

    from chuteflow.config import ContactLawConfig, RegimeConfig, RunConfig, SolverConfig
    d = _schema()["$defs"]
    run = d["run_fields"]["properties"]
    return {"geometry": (GeometryConfig, d["geometry"]["properties"]),
            "run": (RunConfig, {k: v for k, v in run.items()
                                if k not in ("contact", "solver", "regime")}),
            "contact": (ContactLawConfig, run["contact"]["properties"]),
            "solver": (SolverConfig, run["solver"]["properties"]),
            "regime": (RegimeConfig, run["regime"]["properties"])}, fields


def test_schema_and_config_classes_know_the_same_keys():
    sections, fields = _sections()
    for name, (cls, props) in sections.items():
        keys = {f.name for f in fields(cls)} - {"contact", "solver", "regime"}
        assert set(props) == keys - NOT_IN_SCHEMA.get(name, set()), name


def _bounds(spec, defs):
    if "$ref" in spec:
        spec = defs[spec["$ref"].split("/")[-1]]
    return spec


def _build(section, key, value):
    if section == "geometry":
        return geometry_from_dict({key: value})
    if section == "run":
        return run_from_dict({key: value})
    return run_from_dict({section: {key: value}})


def test_schema_and_config_classes_refuse_the_same_out_of_range_values():
    """Every numeric bound of the schema: a value just beyond it is refused by chuteflow.config
    too (so the two cannot drift apart silently); and the bound itself, where the schema allows
    it, is accepted by both."""
    import jsonschema
    sections, _ = _sections()
    defs = _schema()["$defs"]
    checked = 0
    for section, (cls, props) in sections.items():
        for key, spec in props.items():
            spec = _bounds(spec, defs)
            if spec.get("type") not in ("number", "integer"):
                continue
            step = 1 if spec.get("type") == "integer" else 1e-9
            beyond = []
            if "minimum" in spec:
                beyond.append(spec["minimum"] - step)
            if "exclusiveMinimum" in spec:
                beyond.append(spec["exclusiveMinimum"])
            if "maximum" in spec:
                beyond.append(spec["maximum"] + step)
            if "exclusiveMaximum" in spec:
                beyond.append(spec["exclusiveMaximum"])
            for v in beyond:
                v = int(v) if spec.get("type") == "integer" else float(v)
                with pytest.raises(jsonschema.ValidationError):
                    jsonschema.validate(v, spec)
                with pytest.raises(ConfigError, match=key):
                    _build(section, key, v)
                checked += 1
    assert checked >= 25


def test_merge_config_merges_sections_at_every_depth_and_copies():
    from chuteflow.config import merge_config
    base = {"dt": 2e-4, "contact": {"mu": 0.2, "k_r": 5e-4}, "solver": {"tol": 1e-4}}
    over = {"contact": {"mu": 0.3}, "n_steps": 10, "solver": {"method": "nlgs"}}
    out = merge_config(base, over)
    assert out == {"dt": 2e-4, "contact": {"mu": 0.3, "k_r": 5e-4},
                   "solver": {"tol": 1e-4, "method": "nlgs"}, "n_steps": 10}
    out["contact"]["mu"] = 9.0
    assert base["contact"]["mu"] == 0.2 and over["contact"]["mu"] == 0.3
    assert merge_config({"a": {"b": 1}}, {"a": 5}) == {"a": 5}  # a value replaces a section


def test_inert_solver_keys_are_dropped_only_while_inert():
    """threads, and the keys of the removed solver options at their off values (the
    configuration of a run written while they existed) leave a run's identity; a removed
    option that is on stays (run_from_dict refuses it)."""
    from chuteflow.config import drop_inert_solver_keys
    off = {"threads": 2, "coarse_slab_d": 0.0, "coarse_every": 25, "skip_open_every": 0,
           "polish_top_d": 0.0, "polish_tol": 1e-5, "polish_max_iterations": 500,
           "polish_from_star": 0.0, "tol": 1e-4}
    assert drop_inert_solver_keys(off) == {"tol": 1e-4}
    on = {"threads": 2, "coarse_slab_d": 2.0, "coarse_every": 25, "skip_open_every": 4,
          "polish_top_d": 20.0, "polish_tol": 1e-5, "polish_max_iterations": 50}
    assert drop_inert_solver_keys(dict(on)) == {k: v for k, v in on.items() if k != "threads"}
    # the defaults' dictionary has none of them: a run's hash is that of a run written before
    assert not set(run_from_dict({}).to_dict()["solver"]) & {
        "coarse_slab_d", "coarse_every", "skip_open_every", "polish_top_d", "polish_tol",
        "polish_max_iterations", "polish_from_star"}


@pytest.mark.parametrize("key, option", [
    ("coarse_slab_d", "the slab correction"), ("coarse_every", "the slab correction"),
    ("skip_open_every", "skipping open contacts"), ("polish_top_d", "the plug polish"),
    ("polish_tol", "the plug polish"), ("polish_max_iterations", "the plug polish"),
    ("polish_from_star", "the plug polish")])
def test_a_removed_solver_option_is_refused_naming_the_key_as_removed(key, option):
    """A configuration that sets a removed option's key, even at its old off value, gets an
    error naming the key and the option as removed, not a silent default."""
    with pytest.raises(ConfigError, match=f"parameter '{key}' in run.solver was removed: "
                                      f"{option} is no longer a solver option"):
        run_from_dict({"solver": {key: 0}})


def test_the_schema_knows_the_engines_solver_methods():
    """The schema's solver.method is the engine's list (config.SOLVER_METHODS, whose index the
    engine reads), every one of them is accepted, and an unknown one is refused by name."""
    from chuteflow.config import SOLVER_METHODS
    sections, _ = _sections()
    assert sections["solver"][1]["method"]["enum"] == list(SOLVER_METHODS)
    for method in SOLVER_METHODS:
        assert run_from_dict({"solver": {"method": method}}).solver.method == method
    with pytest.raises(ConfigError, match="method"):
        run_from_dict({"solver": {"method": "apgd"}})
