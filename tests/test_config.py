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
