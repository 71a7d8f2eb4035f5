"""The experiment reports stored as package data (qlearn_edu/data/, read by notebook 7): each is what
the current ``dt-robustness`` experiment writes with the settings of its documented command — same
settings, tables, columns, methods and data keys — its tables agree with its own data, and it is
found through ``importlib.resources`` (not a path relative to the working directory)."""

from __future__ import annotations

import inspect
import json
from importlib import resources

import numpy as np
import pytest

from qlearn_edu.data import STORED_REPORTS, stored_report_dict
from qlearn_edu.experiments import get_experiment
from qlearn_edu.plotting.reports import figures_for
from qlearn_edu.widgets.pendulum_policy import load_report

#: A run of the same experiment small enough for a test, with every group of methods on.
TINY = {
    "dts": (0.05, 0.025),
    "seconds": 2.0,
    "n_envs": 4,
    "seeds": 2,
    "checkpoints": 2,
    "long": True,
    "exact_grid": (16, 13),
    "grid_seconds": 2.0,
    "grid_n_envs": 2,
    "seed": 3,
}


@pytest.fixture(scope="module")
def tiny():
    """The current experiment's report at tiny settings, through its JSON form as the documented
    command stores it (``--json --data``: no run-time table, so that a seed gives the same file)."""
    report = get_experiment("dt-robustness")(**TINY)
    return load_report(json.loads(report.to_json(include_data=True, include_timings=False)))


@pytest.fixture(scope="module", params=sorted(STORED_REPORTS))
def stored(request):
    return request.param, load_report(stored_report_dict(request.param))


def _defaults() -> dict:
    f = get_experiment("dt-robustness")
    return {
        k: p.default
        for k, p in inspect.signature(f).parameters.items()
        if p.default is not inspect.Parameter.empty and k != "progress"
    }


def test_stored_reports_are_package_data(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # the working directory plays no part
    for name, (_, command) in STORED_REPORTS.items():
        assert resources.files("qlearn_edu.data").joinpath(name).is_file()
        assert stored_report_dict(name)["experiment"] == "dt-robustness"
        assert command in resources.files("qlearn_edu.data").joinpath("README.md").read_text(encoding="utf-8")
    with pytest.raises(ValueError, match="name must be one of"):
        stored_report_dict("missing.json.gz")


def test_stored_settings_are_the_documented_commands(stored):
    name, report = stored
    options, command = STORED_REPORTS[name]
    want = json.loads(json.dumps({**_defaults(), **options}))  # tuples as lists, as in the JSON
    if want.get("long"):  # --long turns these on
        want.update(ablations=True, tabular=True, pessimistic=True, grid=True)
    got = {k: v for k, v in report.params.items() if k != "gamma_per_second"}
    assert got == want, f"{name} was not made by: {command}"


def test_stored_reports_have_the_current_structure(stored, tiny):
    _, report = stored
    assert report.name == tiny.name == "dt-robustness" and report.title == tiny.title
    assert set(report.params) == set(tiny.params)
    assert [t.title for t in report.tables] == [t.title for t in tiny.tables]
    n_old, n_new = len(report.params["dts"]), len(tiny.params["dts"])
    for old, new in zip(report.tables, tiny.tables, strict=True):
        assert old.columns == new.columns, old.title
        if not old.title.startswith(("Run time", "Grid-DP reference")):  # rows: (method, dt) pairs
            assert {r[0] for r in old.rows} == {r[0] for r in new.rows}, old.title
            assert len(old.rows) * n_new == len(new.rows) * n_old, old.title
    data, fresh = report.data, tiny.data
    assert set(data) == set(fresh) and data["methods"] == fresh["methods"]
    for key in ("curves", "policy_maps", "references", "grid_curves"):  # {dt: {...}}
        a, b = data[key][f"{data['dts'][0]:g}"], fresh[key][f"{fresh['dts'][0]:g}"]
        assert set(a) == set(b), key
    assert set(data["finals"]) == set(fresh["finals"])  # {method: {dt: per-seed scores}}


def test_stored_tables_agree_with_their_data(stored):
    _, report = stored
    p, data = report.params, report.data
    assert data["dts"] == p["dts"] == [0.05, 0.01, 0.002]
    theta, omega = np.asarray(data["theta"]), np.asarray(data["omega"])
    rows = {(r[0], r[1]): r for t in report.tables if t.title.startswith("Pendulum") for r in t.rows}
    for dt in p["dts"]:
        curves = data["curves"][f"{dt:g}"]
        np.testing.assert_allclose(
            curves["seconds"],
            p["n_envs"] * p["seconds"] * np.arange(1, p["checkpoints"] + 1) / p["checkpoints"],
        )
        for method in data["methods"]:
            runs = np.asarray(curves[method])
            assert runs.shape == (p["checkpoints"], p["seeds"])
            final = runs[-1]  # each seed's final score, mean over the start states
            row = rows[(method, dt)]
            assert row[2] == pytest.approx(final.mean()) and row[4] == pytest.approx(np.median(final))
            assert row[3] == pytest.approx(final.std(ddof=1) / np.sqrt(final.size))
            assert row[5] == pytest.approx(final.min()) and row[6] == pytest.approx(final.max())
        for ref, value in data["references"][f"{dt:g}"].items():
            assert rows[(ref, dt)][2] == pytest.approx(value)
        for policy in data["policy_maps"][f"{dt:g}"].values():
            policy = np.asarray(policy)
            assert policy.shape == (theta.size, omega.size) and set(np.unique(policy)) <= {0, 1, 2}
    assert figures_for(report).keys() == {
        "learning-curves",
        "score-vs-dt",
        "policies",
        "grid-curves",
        "method-curves",
    }


def test_regenerating_gives_the_same_tables(tiny):
    again = [t for t in get_experiment("dt-robustness")(**TINY).tables if not t.title.startswith("Run time")]
    for a, b in zip(tiny.tables, again, strict=True):
        assert json.loads(json.dumps(b.to_dict()))["rows"] == a.rows, a.title


def test_load_report_round_trip(tmp_path, tiny):
    path = tmp_path / "report.json"
    path.write_text(tiny.to_json(include_data=True), encoding="utf-8")
    back = load_report(path)
    assert [t.to_dict() for t in back.tables] == [t.to_dict() for t in tiny.tables]
    assert back.params == tiny.params and back.notes == tiny.notes and back.data == tiny.data
    with pytest.raises(ValueError, match="not a report: missing"):
        load_report({"title": "x"})
