"""The README's paper-scale block: made from the published campaign's tables, and the same as
they are (it cannot drift from what published/paper holds)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from chuteflow import publish

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_block_is_the_published_campaigns_tables():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert publish.readme_results(text, ROOT / "published" / "paper") == text, (
        "README.md's paper-scale block is out of date: run `chuteflow readme-results`")


def _published(tmp_path, comparison, trends, statuses, n_table_runs):
    (tmp_path / "tables").mkdir(parents=True)
    pd.DataFrame(comparison).to_csv(tmp_path / "tables" / "paper_comparison.csv", index=False)
    pd.DataFrame(trends).to_csv(tmp_path / "tables" / "trends.csv", index=False)
    pd.DataFrame(dict(run_id=[f"r{i}" for i in range(len(statuses))], status=statuses)).to_csv(
        tmp_path / "campaign.csv", index=False)
    pd.DataFrame(dict(run_id=[f"r{i}" for i in range(n_table_runs)])).to_csv(
        tmp_path / "tables" / "runs.csv", index=False)
    return tmp_path


def test_the_summary_of_a_synthetic_campaign(tmp_path):
    pub = _published(
        tmp_path,
        dict(quantity=["mu0", "k_umax"], description=["", ""], paper_reported=[0.253, 0.08],
             measured=[0.24567, None], uncertainty=[0.00283, None], n=[7, 0],
             agree=["yes", None], note=["", "not fitted: needs >= 2 points | got 0"]),
        dict(trend=["Z_vs_Bo"], description=["Z grows with Bo_g (Fig. 14)"], paper_sign=[1],
             geometry=["main"], slope=[-0.01234], slope_err=[0.0041], n=[12],
             verdict=["opposite"]),
        ["done"] * 5 + ["not made"] * 2 + ["in progress"], n_table_runs=5)
    lines = publish.results_summary(pub).splitlines()
    assert "**5 of the campaign's 8 runs ended**" in lines[0] and ", 5 in the tables" in lines[0]
    rows = {l.split(" | ")[0].lstrip("| "): l for l in lines if l.startswith("| ")}
    # the value to the error's two significant digits; a fit not made says why (no "|" in it)
    assert rows["μ0 of μ(I) (Fig. 9b)"] == "| μ0 of μ(I) (Fig. 9b) | 0.253 | 0.2457 ± 0.0028 | 7 | yes |"
    assert rows["k = τ_c/(F_c/d) from u_max (Sec. V B)"].endswith(
        "| 0.08 | not fitted: needs >= 2 points / got 0 | 0 | – |")
    assert rows["Z grows with Bo_g (Fig. 14)"] == (
        "| Z grows with Bo_g (Fig. 14) | + | -0.0123 ± 0.0041 | 12 | opposite |")


def test_the_block_is_replaced_between_its_markers_only(tmp_path):
    pub = _published(tmp_path, dict(quantity=["mu0"], description=[""], paper_reported=[0.253],
                                    measured=[0.25], uncertainty=[0.01], n=[3], agree=["yes"],
                                    note=[""]),
                     dict(trend=[], description=[], paper_sign=[], geometry=[], slope=[],
                          slope_err=[], n=[], verdict=[]), ["done"] * 3, 3)
    text = f"# t\n\nbefore\n{publish.README_BEGIN}\nold line\n{publish.README_END}\nafter\n"
    new = publish.readme_results(text, pub)
    assert new.startswith(f"# t\n\nbefore\n{publish.README_BEGIN}\n")
    assert new.endswith(f"{publish.README_END}\nafter\n") and "old line" not in new
    assert publish.readme_results(new, pub) == new  # idempotent
    with pytest.raises(ValueError, match="no block"):
        publish.readme_results("# no markers\n", pub)
