"""k-fold hold-out validation and the predicted accuracy map."""
from __future__ import annotations

import json

import numpy as np
import pytest

from calib.app.demo import demo_truth
from calib.app.simulate import simulate_measurements, table_v_truth, validation_sets
from calib.cell import cell_to_toml, default_cell
from calib.cli import main
from calib.crossval import accuracy_map, cross_validate, folds, pooled_sigma, target_error_estimate, zero_uncertainty
from calib.errors import InputError
from calib.identify import identify, predicted_tcp_std
from calib.measurements import write_csv
from calib.model import identification_jacobian, tcp
from calib.plan import calibration_plan

from test_drift import campaign


def test_folds_are_balanced_over_the_balls_and_seeded():
    cell = default_cell()
    m = simulate_measurements(table_v_truth(cell), calibration_plan(cell, 10, seed=0), 0.0)
    f = folds(m, 5, seed=3)
    assert np.array_equal(f, folds(m, 5, seed=3)) and not np.array_equal(f, folds(m, 5, seed=4))
    for b in (1, 2, 3):
        assert np.bincount(f[m.ball == b], minlength=5).tolist() == [2] * 5
    with pytest.raises(InputError, match="k ≥ 2"):
        folds(m, 1)


def test_exact_measurements_are_predicted_exactly():
    cell = default_cell()
    m = simulate_measurements(table_v_truth(cell), calibration_plan(cell, 15, seed=1), 0.0)
    cv = cross_validate(cell, m, k=5)
    assert cv.rms_mm < 1e-6 and cv.fold_rms_mm.shape == (5,)


def test_noise_shows_in_the_held_out_error_more_than_in_training():
    cell = default_cell()
    m = simulate_measurements(table_v_truth(cell), calibration_plan(cell, 15, seed=1), 0.01, seed=2)
    cv = cross_validate(cell, m, k=5)
    # σ = 0.01 mm per coordinate: held-out ≈ σ·√3·√(1 + p/m) > training ≈ σ·√3·√(1 − p/m)
    assert 0.015 < cv.rms_mm < 0.03 and cv.training_rms_mm < cv.rms_mm


@pytest.fixture(scope="module")
def noisy():
    """45 measurements of the exact model with σ = 0.01 mm Gaussian noise per coordinate."""
    cell = default_cell()
    truth = table_v_truth(cell)
    m = simulate_measurements(truth, calibration_plan(cell, 15, seed=1), 0.01, seed=2)
    return cell, truth, m, identify(cell, m), cross_validate(cell, m, k=5)


def test_hold_out_sigma_is_the_noise_level(noisy):
    cell, truth, m, res, cv = noisy
    # leverage-exact: E[Σ‖e‖²] = σ²·weight, weight = 3·45 + the held-out leverages (> 0)
    assert 3 * m.n < cv.sigma_weight < 3 * m.n * 2
    assert 0.0085 < cv.sigma_mm < 0.0115 and len(cv.models) == 5
    assert cv.sigma_mm == pytest.approx(np.sqrt(np.sum(cv.errors ** 2) / cv.sigma_weight))


def test_target_estimate_is_the_covariance_expectation_and_its_spread(noisy):
    cell, truth, m, res, cv = noisy
    q = validation_sets(cell, seed=0, n_target=80, n_workspace=1)["target"].q
    est = target_error_estimate(res, q, cv.sigma_mm)
    scale = cv.sigma_mm / res.fit["sigma_mm"]
    assert est.rms_mm == pytest.approx(np.sqrt(np.mean(predicted_tcp_std(res, q) ** 2)) * scale, rel=1e-9)
    assert est.low_mm < est.rms_mm < est.high_mm and 2 < est.effective_dof < 31
    # the interval against draws of δp ~ N(0, C·scale²): Q = mean over q of ‖J δp‖²
    rng = np.random.default_rng(0)
    dp = rng.multivariate_normal(np.zeros(len(res.names)), res.covariance * scale ** 2, size=4000)
    J = identification_jacobian(res.model, q, res.names, torque_geometry=False)
    rms = np.sqrt(np.mean(np.sum(np.einsum("nip,dp->dni", J, dp) ** 2, axis=2), axis=1))
    assert np.sqrt(np.mean(rms ** 2)) == pytest.approx(est.rms_mm, rel=0.05)
    assert np.quantile(rms, 0.05) == pytest.approx(est.low_mm, rel=0.05)
    assert np.quantile(rms, 0.95) == pytest.approx(est.high_mm, rel=0.05)
    # the device zero point adds in quadrature: a number on each of the three axes, or principal σs
    u = 0.002
    assert target_error_estimate(res, q, cv.sigma_mm, zero_mm=u).rms_mm == pytest.approx(np.hypot(est.rms_mm, np.sqrt(3) * u))
    one = target_error_estimate(res, q, cv.sigma_mm, zero_mm=[u, 0.0, 0.0])
    assert one.rms_mm == pytest.approx(np.hypot(est.rms_mm, u)) and one.zero_mm == pytest.approx(u)
    with pytest.raises(InputError, match="zero point uncertainty"):
        target_error_estimate(res, q, cv.sigma_mm, zero_mm=[-u])
    # twice the error level, twice the estimate; pooling with weights
    assert target_error_estimate(res, q, 2 * cv.sigma_mm).rms_mm == pytest.approx(2 * est.rms_mm)
    assert pooled_sigma(cv, cv) == pytest.approx(cv.sigma_mm)
    with pytest.raises(InputError, match="no hold-out evidence"):
        pooled_sigma(None)


def test_a_missing_parameter_shows_in_the_hold_out_sigma(noisy):
    cell, truth, m, res, _ = noisy
    names = [n for n in res.names if n != "a2"]  # the truth's a2 is 0.13 mm off nominal
    cv = cross_validate(cell, m, k=5, names=names)
    fit = identify(cell, m, names=names).fit["sigma_mm"]
    assert cv.sigma_mm > fit > 1.5 * 0.01  # measured 0.0202 > 0.0188 (the noise: 0.01)


def test_the_true_target_rms_lies_in_the_estimates_interval_as_often_as_it_says():
    """Closed-loop campaigns of the simulated cell (45 measurements), seeds 0–5, the first six
    (not picked): the estimate's 90 % interval holds the true RMS error over the target sphere
    in at least 4 of the 6 (fewer has probability 1.3 % under Binomial(6, 0.9); measured 4:
    seeds 1 and 2 lie below it, benchmarks/crossval.py: 17 of seeds 0–19, docs/validation.md),
    and the pooled estimate matches the pooled truth, sqrt(Σ est² / Σ true²) within 0.7–1.4
    (the model's realised mean square scatters ≈ 45 % a seed, 3 σ of the mean of six; measured
    1.05). One seed alone says little: the realised error scatters 0.75–1.96 × the estimate."""
    cell = default_cell()
    inside, est2, true2 = 0, 0.0, 0.0
    for seed in range(6):
        truth = demo_truth(cell, seed).replace(base=cell.model.base, tool=cell.model.tool)
        m, _ = campaign(cell, truth, calibration_plan(cell, per_ball=15, seed=seed), seed)
        res = identify(cell, m)
        q = validation_sets(cell, seed=seed, n_target=200, n_workspace=10)["target"].q
        true = np.sqrt(np.mean(np.sum((tcp(res.model, q) - tcp(truth, q)) ** 2, axis=1)))
        est = target_error_estimate(res, q, cross_validate(cell, m, k=5, seed=seed).sigma_mm,
                                    zero_mm=zero_uncertainty(cell))
        inside += int(est.low_mm <= true <= est.high_mm)
        est2, true2 = est2 + est.rms_mm ** 2, true2 + true ** 2
    assert inside >= 4
    assert 0.7 <= np.sqrt(est2 / true2) <= 1.4


def test_accuracy_map_grows_away_from_the_balls():
    cell = default_cell()
    m = simulate_measurements(table_v_truth(cell), calibration_plan(cell, 15, seed=1), 0.01, seed=2)
    amap = accuracy_map(cell, identify(cell, m), n_target=60, n_workspace=80)
    d = amap.to_dict()
    assert d["target"]["n"] == 60 and d["workspace"]["n"] == 80
    assert d["workspace"]["rms_mm"] > d["target"]["rms_mm"] > 0
    assert np.all(amap.target_distance <= 200 + 1e-6)


def test_cli_crossval_json_and_report(tmp_path, capsys):
    cell = default_cell()
    m = simulate_measurements(table_v_truth(cell), calibration_plan(cell, 8, seed=1), 0.005, seed=2)
    write_csv(m, tmp_path / "m.csv")
    (tmp_path / "cell.toml").write_text(cell_to_toml(cell), encoding="utf-8")
    assert main(["crossval", str(tmp_path / "cell.toml"), str(tmp_path / "m.csv"), "-k", "4", "--json",
                 "--report", str(tmp_path / "rep")]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["crossval"]["k"] == 4 and len(doc["crossval"]["fold_rms_mm"]) == 4
    assert doc["predicted"]["target"]["rms_mm"] > 0
    md = (tmp_path / "rep" / "report.md").read_text(encoding="utf-8")
    assert "](accuracy_map.png)" in md and (tmp_path / "rep" / "accuracy_map.png").stat().st_size > 1000
    assert main(["crossval", str(tmp_path / "cell.toml"), str(tmp_path / "m.csv"), "-k", "1"]) == 1
    assert "k ≥ 2" in capsys.readouterr().err


def test_zero_uncertainty_comes_from_the_cell():
    from calib.cell import DEFAULT_CALIBRATOR_TOLERANCE_MM, cell_from_dict

    # zeroed on the calibrator: its sphere's radius error, ±tolerance/2 on the three stems alike
    assert zero_uncertainty(default_cell()) == pytest.approx([DEFAULT_CALIBRATOR_TOLERANCE_MM / 2, 0, 0])
    assert zero_uncertainty(cell_from_dict({"device": {"calibrator_tolerance": 0.004}}, source="c.toml")
                            ) == pytest.approx([0.002, 0, 0])
    assert np.array_equal(zero_uncertainty(cell_from_dict({"certificate": {"zero_uncertainty": 0}}, source="c.toml")),
                          np.zeros(3))
    assert zero_uncertainty(cell_from_dict({"certificate": {"zero_uncertainty": 0.001}}, source="c.toml")
                            ) == pytest.approx([0.001] * 3)
    with pytest.raises(InputError, match=r"c.toml: \[certificate\] zero_uncertainty: must be ≥ 0 mm"):
        cell_from_dict({"certificate": {"zero_uncertainty": -0.001}}, source="c.toml")


def test_the_type_b_zero_term_is_the_simulated_zero_settings_covariance():
    """The budget assumes the world's model: the zero-set device's offset o (tool frame) over
    seeds has E[o oᵀ] = U diag(σ²) Uᵀ, σ = zero_uncertainty(cell), one direction (1, 1, 1)/√3."""
    from calib.app.sim import DeviceSpec, SimulatedCell

    cell = default_cell()
    o = np.array([SimulatedCell(cell.model, cell, DeviceSpec.from_cell(cell), seed=s).zero_error for s in range(400)])
    cov = o.T @ o / len(o)
    w, U = np.linalg.eigh(cov)
    assert w[:2] == pytest.approx([0, 0], abs=1e-15)
    assert abs(U[:, 2] @ np.ones(3)) / np.sqrt(3) == pytest.approx(1.0)
    assert np.sqrt(w[2]) == pytest.approx(np.linalg.norm(zero_uncertainty(cell)), rel=0.08)
