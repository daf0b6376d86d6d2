"""calib.app.demo_accuracy: the first-order split of the demo's target-sphere error and the
predicted max of a plan under the demo's error model."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from calib.app.demo import demo_truth
from calib.app.demo_accuracy import error_map, predicted_max, systematic_readings, white_sigma
from calib.app.sim import DeviceSpec, SimulatedCell
from calib.cell import cell_from_dict, default_cell
from calib.identify import identify
from calib.ik import solve_batch
from calib.measurements import measurements_from_arrays
from calib.model import fk, tcp
from calib.plan import calibration_plan, validation_plan


@pytest.fixture(scope="module")
def case():
    cell = default_cell()
    truth = demo_truth(cell, 3)
    plan = calibration_plan(cell, per_ball=8, seed=3)
    # the joints at which the true robot's TCP is on the balls, as the closed loop leaves them
    q, ok = solve_batch(truth, fk(cell.model, plan.q), plan.q)
    assert ok.all()
    plan = replace(plan, q=q)
    centre, radius = cell.target_sphere
    qt = validation_plan(cell, 40, seed=5, sphere=(centre, radius)).q
    return cell, truth, plan, qt


@pytest.mark.parametrize("drift", [False, True])
def test_the_error_map_predicts_what_the_identification_does_with_a_given_measurement_error(case, drift):
    cell, truth, plan, qt = case
    rng = np.random.default_rng(1)
    d = rng.normal(0.0, 0.003, (len(plan), 3))  # mm in {W}: true TCP + R r − ball centre
    T = fk(truth, plan.q)
    target = cell.ball_centres[plan.ball - 1]
    r = np.einsum("nji,nj->ni", T[:, :3, :3], target + d - T[:, :3, 3])
    meas = measurements_from_arrays(plan.ball, plan.q, r, plan.config, source="<test>")
    res = identify(cell, meas, use_r=True, drift=drift, ball_uncertainty=False)
    actual = tcp(res.model, qt) - tcp(truth, qt)
    linear = (error_map(res.model, plan.q, res.names, qt, drift) @ d.ravel())
    assert np.abs(actual - linear).max() < 0.01 * np.abs(actual).max()
    assert np.abs(actual).max() > 0.002  # the error is not absorbed: the test can fail


def test_the_systematic_readings_are_each_balls_radius_error_and_the_zero_setting(case):
    cell, truth, plan, _ = case
    # the indicators' own error is 0 at their zero: with exact balls and calibrator nothing is left
    exact = SimulatedCell(truth, cell, DeviceSpec(calibrator_tolerance_mm=0.0, ball_tolerance_mm=0.0), seed=0)
    assert exact.device.accuracy_mm == 0.003
    assert np.array_equal(systematic_readings(exact, plan.ball), np.zeros((len(plan), 3)))
    world = SimulatedCell(truth, cell, DeviceSpec(), seed=0)
    s = systematic_readings(world, np.array([1, 2, 3]))
    # a larger ball meets every stem earlier: every stem reads it nearer by its radius error
    assert np.allclose(s - world.zero_error, -world.ball_radius_error[:, None] * np.ones(3))
    assert np.all(world.zero_error == world.calibrator_radius_error) and world.calibrator_radius_error != 0


def test_at_the_zero_set_position_the_indicators_read_only_the_calibrators_error(case):
    """Zeroed on the calibrator, a ball centred at the TCP reads the calibrator sphere's radius
    error on every stem, whatever the indicators' accuracy; away from zero their error curve."""
    cell, truth, plan, _ = case
    q = plan.q[0]  # the true TCP at the centre of ball plan.ball[0]
    perfect_balls = DeviceSpec(ball_tolerance_mm=0.0)
    for seed in range(8):
        world = SimulatedCell(truth, cell, perfect_balls, seed=seed)
        h = world.calibrator_radius_error
        r = world.readings_at(q)  # a nominal ball: the calibrator's error, and the curve over that µm
        slope = np.max(2 * np.pi * world.err_amp / world.err_period)
        assert np.all(np.abs(r - h) <= slope * abs(h) + 1e-9) and np.all(np.abs(r) < 0.0013)
        assert np.abs(world.err_amp * np.sin(world.err_phase)).max() > 1e-4  # what the old zero read
        world.ball_radius_error[:] = h  # a ball like the calibrator's sphere: exactly the zero-set position
        assert np.abs(world.readings_at(q)).max() < 1e-9
    exact = SimulatedCell(truth, cell, replace(perfect_balls, calibrator_tolerance_mm=0.0), seed=3)
    assert np.abs(exact.readings_at(q)).max() < 1e-9
    # 0.4 mm off along the stems, the curve's error relative to its zero shows, at most 2·accuracy
    T = fk(truth, q)[0]
    T[:3, 3] -= T[:3, :3] @ np.linalg.solve(exact.stems, np.full(3, 0.4))  # every stem 0.4 mm from zero
    q_off = solve_batch(truth, T[None], q[None])[0][0]
    y = exact.readings_at(q_off)
    curve = exact.err_amp * (np.sin(2 * np.pi * 0.4 / exact.err_period + exact.err_phase) - np.sin(exact.err_phase))
    assert np.abs(y - 0.4 - curve).max() < 1e-9 and 1e-4 < np.abs(curve).max() <= 2 * 0.003


def test_the_zero_setting_is_drawn_deterministically_from_the_calibrators_tolerance(case):
    cell, truth, _, _ = case
    a = SimulatedCell(truth, cell, DeviceSpec(), seed=5)
    b = SimulatedCell(truth, cell, DeviceSpec(), seed=5)
    assert a.calibrator_radius_error == b.calibrator_radius_error
    # its own stream: every other draw of the world is the one of a world without it
    c = SimulatedCell(truth, cell, DeviceSpec(calibrator_tolerance_mm=0.0), seed=5)
    assert np.array_equal(a.ball_radius_error, c.ball_radius_error) and np.array_equal(a.stems, c.stems)
    assert c.calibrator_radius_error == 0.0
    h = np.array([SimulatedCell(truth, cell, DeviceSpec(calibrator_tolerance_mm=0.004), seed=s).calibrator_radius_error
                  for s in range(300)])
    assert np.all(np.abs(h) <= 0.002) and h.min() < -0.0018 and h.max() > 0.0018
    assert DeviceSpec.from_cell(cell_from_dict({"device": {"calibrator_tolerance": 0.001}}, source="c.toml")
                                ).calibrator_tolerance_mm == 0.001


def test_the_predicted_max_grows_with_the_scatter_and_counts_the_draws_within_the_limit(case):
    cell, _, plan, qt = case
    quiet = DeviceSpec(repeatability_sigma_mm=0.001, noise_mm=0.0, accuracy_mm=0.0, ball_tolerance_mm=0.0)
    loud = DeviceSpec(repeatability_sigma_mm=0.004, noise_mm=0.0, accuracy_mm=0.0, ball_tolerance_mm=0.0)
    assert white_sigma(quiet) == pytest.approx(np.sqrt(0.001**2 + 0.001**2 / 12))
    a = predicted_max(cell, plan.q, plan.ball, [qt], drift=False, device=quiet, draws=40)
    b = predicted_max(cell, plan.q, plan.ball, [qt], drift=False, device=loud, draws=40)
    assert 2.5 < b.median / a.median < 4.5
    assert a.median <= a.p90
    assert predicted_max(cell, plan.q, plan.ball, [qt], drift=False, device=loud, draws=10, limit=1.0).share_within == 1.0
    assert predicted_max(cell, plan.q, plan.ball, [qt], drift=False, device=loud, draws=10, limit=1e-6).share_within == 0.0
