# Copyright 2026 The CMG Stack Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""VSAC + SGCMG feedback: weighted SR steering (5.8)-(5.11) and Cases 1-5 of Table 5.4."""

import pathlib

from cmg_dynamics.multibody import VsacSpacecraft
from cmg_steering.vsac_scenarios import main, run_case, SETTLING_BAND, TABLE_5_4
from cmg_steering.vsac_steering import (hinge_acceleration_bounds, momentum_rate_demand,
                                        VsacSteering, weighted_sr_inverse)
import numpy as np
import pytest

SC = VsacSpacecraft.hibari()
W = np.array([1e4] * 4 + [1.0] * 4)
LIMIT = np.pi / 2
#: Simulated time per case in the tests [s]; every case settles within 85 s.
DURATION = 100.0


def jacobian(theta_V, theta_C):
    return SC.steering_jacobian(np.asarray(theta_V, float), np.deg2rad(theta_C))


def test_eq_5_9_needs_the_missing_transpose():
    """(5.9) as printed, W^-1 [H W^-1 H^T + lam E]^-1, is 8x8 times 3x3: it cannot be meant."""
    H = jacobian([0.2, -0.1, 0.3, 0.0], [10.0, 20.0, -30.0, 40.0])
    M = H / W @ H.T
    with pytest.raises(ValueError):
        np.diag(1.0 / W) @ np.linalg.inv(M)
    # the corrected form solves H x = -b exactly for lam = 0 ...
    b = np.array([0.01, -0.02, 0.03])
    x = -weighted_sr_inverse(H, W, 0.0, np.eye(3)) @ b
    np.testing.assert_allclose(H @ x, -b, atol=1e-15)
    # ... and is the W-weighted minimum-norm solution: x = W^-1/2 pinv(H W^-1/2) (-b)
    s = 1.0 / np.sqrt(W)
    np.testing.assert_allclose(x, s * (np.linalg.pinv(H * s) @ -b), rtol=1e-9, atol=1e-15)


def test_jitter_and_regularization_are_table_5_3():
    law = VsacSteering()
    t = 0.37
    expected = 0.01 * np.sin(2 * np.pi * t + np.array([0.0, 1.0, 2.0]) / 3.0)
    np.testing.assert_allclose(law.epsilon(t), expected, atol=1e-17)
    E = law.jitter(t)
    np.testing.assert_allclose(E, [[1, expected[2], expected[1]], [expected[2], 1, expected[0]],
                                   [expected[1], expected[0], 1]], atol=1e-17)
    # Case 5 start: det(H_VC H_VC^T) = 0, so lambda = lambda0 = 1e-5 ...
    det5, lam5 = law.regularization(jacobian(np.zeros(4), [90, -90, 90, -90]))
    assert abs(det5) < 1e-20 and lam5 == pytest.approx(1e-5, rel=1e-12)
    # ... while at the nominal start det = 0.0173 and lambda = 1e-5 exp(-1730) = 0
    det1, lam1 = law.regularization(jacobian(np.zeros(4), [0, 0, 0, 0]))
    assert det1 == pytest.approx(0.017319, rel=1e-4) and lam1 == 0.0


def test_demand_eq_5_8_reduces_to_eq_5_11_at_zero_momentum():
    rng = np.random.default_rng(3)
    T_r, omega = rng.normal(size=3), rng.normal(size=3)
    H_omega = SC.inertia(rng.uniform(-1, 1, 4))
    np.testing.assert_allclose(momentum_rate_demand(T_r, omega, H_omega, np.zeros(3)),
                               T_r - np.cross(omega, H_omega @ omega), atol=1e-15)
    L_g = rng.normal(size=3)
    np.testing.assert_allclose(momentum_rate_demand(T_r, omega, H_omega, L_g),
                               T_r + np.cross(omega, L_g - H_omega @ omega), atol=1e-15)


def test_output_delivers_the_demand_eq_5_7():
    """Away from singularities and limits, H_VC [theta_V_ddot; theta_C_dot] = -b."""
    law = VsacSteering(hinge_rate_damping=0.0)
    theta_V, theta_C = np.array([0.2, -0.3, 0.1, 0.4]), np.deg2rad([10.0, 20.0, -30.0, 40.0])
    H_omega, H_thetaV = SC.momentum_matrices(theta_V)
    A = SC.cmg.jacobian(theta_C)
    T_r, omega = np.array([0.02, -0.01, 0.03]), np.array([0.01, 0.02, -0.01])
    out = law.command(0.3, T_r, omega, H_omega, H_thetaV, A, np.zeros(3), theta_V, np.zeros(4))
    H = np.hstack([H_thetaV, A])
    np.testing.assert_allclose(H @ np.concatenate([out.theta_V_ddot, out.theta_C_dot]),
                               -(T_r - np.cross(omega, H_omega @ omega)), atol=1e-15)
    assert not out.saturated.any()
    # W = 1e4 on the hinges: the CMGs carry most of the torque, the VSAC far less than with W = I
    torque_V = np.linalg.norm(H_thetaV @ out.theta_V_ddot)
    torque_C = np.linalg.norm(A @ out.theta_C_dot)
    assert torque_V < 0.2 * torque_C
    even = VsacSteering(weights=(1.0,) * 8, hinge_rate_damping=0.0).command(
        0.3, T_r, omega, H_omega, H_thetaV, A, np.zeros(3), theta_V, np.zeros(4))
    assert torque_V < 0.25 * np.linalg.norm(H_thetaV @ even.theta_V_ddot)


def test_hinge_rate_damping_acts_in_the_null_space_only():
    theta_V, theta_V_dot = np.array([0.2, -0.3, 0.1, 0.4]), np.array([0.05, -0.02, 0.03, 0.01])
    theta_C = np.deg2rad([10.0, 20.0, -30.0, 40.0])
    H_omega, H_thetaV = SC.momentum_matrices(theta_V)
    A = SC.cmg.jacobian(theta_C)
    args = (0.3, np.array([0.02, -0.01, 0.03]), np.zeros(3), H_omega, H_thetaV, A, np.zeros(3),
            theta_V, theta_V_dot)
    literal = VsacSteering(hinge_rate_damping=0.0).command(*args)
    damped = VsacSteering(hinge_rate_damping=0.1).command(*args)
    H = np.hstack([H_thetaV, A])
    x_l = np.concatenate([literal.theta_V_ddot, literal.theta_C_dot])
    x_d = np.concatenate([damped.theta_V_ddot, damped.theta_C_dot])
    np.testing.assert_allclose(H @ x_d, H @ x_l, atol=1e-15)
    # the hinges decelerate: the damping part opposes theta_V_dot
    assert np.all((damped.theta_V_ddot - literal.theta_V_ddot) * theta_V_dot < 0.0)


def test_hinge_bounds_bring_a_hinge_to_rest_at_the_stop():
    dt, braking = 0.01, 0.02
    lo, hi = hinge_acceleration_bounds(np.array([LIMIT, -LIMIT, 0.0]), np.zeros(3), LIMIT,
                                       braking, dt)
    np.testing.assert_allclose([hi[0], lo[1]], 0.0, atol=1e-15)   # resting at a stop
    assert hi[2] > 1.0 and lo[2] < -1.0
    # a hinge pushed at its upper bound every period slides into the stop
    theta, rate = 1.2, 0.1
    for _ in range(5000):
        _, a = hinge_acceleration_bounds(np.array([theta]), np.array([rate]), LIMIT, braking, dt)
        a = min(a[0], 1.0)
        theta, rate = theta + rate * dt + 0.5 * a * dt * dt, rate + a * dt
        assert theta <= LIMIT + 1e-12
    assert theta == pytest.approx(LIMIT, abs=1e-6) and abs(rate) < 1e-4


def test_saturated_hinge_hands_its_torque_to_the_cmgs():
    """Hinge 1 near +90 deg moving up: it brakes at its bound, the rest still delivers -b."""
    law = VsacSteering(hinge_rate_damping=0.0)
    theta_V = np.array([LIMIT - 0.002, 0.0, -0.3, 0.0])
    theta_V_dot = np.array([0.02, 0.0, 0.0, 0.0])
    theta_C = np.deg2rad([10.0, 20.0, -30.0, 40.0])
    H_omega, H_thetaV = SC.momentum_matrices(theta_V)
    A = SC.cmg.jacobian(theta_C)
    T_r = -5.0 * H_thetaV[:, 0] * 1e-3         # asks hinge 1 to speed up towards its stop
    args = (0.0, T_r, np.zeros(3), H_omega, H_thetaV, A, np.zeros(3), theta_V, theta_V_dot)
    free = VsacSteering(hinge_rate_damping=0.0, hinge_limit=np.inf).command(*args)
    out = law.command(*args)
    lo, hi = hinge_acceleration_bounds(theta_V, theta_V_dot, LIMIT, law.hinge_braking, 0.01)
    assert free.theta_V_ddot[0] > hi[0]
    assert out.saturated.tolist() == [True, False, False, False]
    assert out.theta_V_ddot[0] == pytest.approx(hi[0], abs=1e-15) and hi[0] < 0.0
    H = np.hstack([H_thetaV, A])
    np.testing.assert_allclose(H @ np.concatenate([out.theta_V_ddot, out.theta_C_dot]),
                               -out.demand, atol=1e-12)
    assert np.linalg.norm(out.theta_C_dot) > np.linalg.norm(free.theta_C_dot)


def test_invalid_steering_parameters_are_rejected():
    with pytest.raises(ValueError, match='weights'):
        VsacSteering(weights=(1.0, 1.0))
    with pytest.raises(ValueError, match='hinge_braking'):
        VsacSteering(hinge_braking=0.0)
    with pytest.raises(ValueError, match='lambda0'):
        VsacSteering(lambda0=-1.0)


@pytest.fixture(scope='module')
def runs():
    return {number: run_case(number, duration=DURATION) for number in TABLE_5_4}


@pytest.mark.parametrize('number', sorted(TABLE_5_4))
def test_case_converges_below_0_1_deg_within_hinge_limits(runs, number):
    run = runs[number]
    summary = run.summary()
    assert summary['finite']
    assert run.error[0] == pytest.approx(TABLE_5_4[number].angle, abs=1e-12)
    assert summary['final_error_deg'] < 0.1
    assert run.settling_time() < 90.0
    assert np.all(run.error[run.t >= 90.0] < SETTLING_BAND)
    assert np.max(np.abs(run.theta_V)) <= LIMIT
    assert summary['momentum_drift'] < 1e-12
    # the damping leaves the spacecraft at rest
    assert np.max(np.abs(run.theta_V_dot[-1])) < 1e-3
    assert np.linalg.norm(run.omega_BN_B[-1]) < 1e-4


def test_case_2_reaches_the_hinge_stop_softly(runs):
    run = runs[2]
    assert np.max(np.abs(run.theta_V)) == pytest.approx(LIMIT, abs=1e-9)
    assert run.saturated.any()
    assert run.plant_counts['max_impact_speed'] < 1e-3       # [rad/s]: braked, not a crash


def test_case_5_starts_at_the_system_singularity_and_escapes(runs):
    run = runs[5]
    assert abs(run.condition[0]) < 1e-20
    assert run.regularization[0] == pytest.approx(1e-5, rel=1e-9)
    assert np.all(np.isfinite(run.theta_C_dot)) and np.all(np.isfinite(run.theta_V_ddot))
    assert np.max(run.condition[run.t[:-1] > 20.0]) > 1e-3     # away from the singularity
    assert np.max(np.abs(run.theta_C_dot)) > 1.0                # the jitter-driven spike


def test_case_4_starts_cmg_singular_with_nonzero_cmg_momentum(runs):
    run = runs[4]
    A = SC.cmg.jacobian(np.asarray(TABLE_5_4[4].theta_C0))
    assert np.linalg.det(A @ A.T) / SC.cmg.wheel_momentum ** 6 < 1e-3
    # zero total momentum with h_c = [0, 0, 1.105 h_w]: the body starts turning about -Z
    h_c = SC.cmg.momentum(np.asarray(TABLE_5_4[4].theta_C0))
    np.testing.assert_allclose(h_c / SC.cmg.wheel_momentum, [0, 0, 1.1054], atol=1e-4)
    assert run.omega_BN_B[0, 2] == pytest.approx(-h_c[2] / SC.inertia(np.zeros(4))[2, 2])


def test_main_writes_one_plot_per_case(tmp_path, capsys):
    assert main(['--cases', '1', '5', '--duration', '1.0', '--output-dir', str(tmp_path)]) == 0
    for number in (1, 5):
        path = tmp_path / f'case{number}.png'
        assert path.stat().st_size > 10_000
    assert 'case=5' in capsys.readouterr().out


def _node_path_run(case, steps, target_step):
    """Run the graph's cores in order: plant_node's VsacJointPlant, registry law, QF."""
    from cmg_dynamics.multibody import vsac_spacecraft_from_parameters
    from cmg_dynamics.parameters import load_parameter_file
    from cmg_dynamics.plants import joint_values, plant_from_parameters
    from cmg_dynamics.ros_node import package_defaults
    from cmg_steering import laws
    from cmg_steering.attitude_law import GAINS_SLEW

    values = package_defaults(('cmg_dynamics', 'spacecraft.param.yaml'),
                              ('cmg_dynamics', 'plant.param.yaml'),
                              ('cmg_steering', 'controller.param.yaml'),
                              ('cmg_steering', 'steering.param.yaml'))
    values.update(load_parameter_file(
        pathlib.Path(__file__).resolve().parents[1] / 'config/vsac.param.yaml'))
    values['initial.gimbal_angles'] = list(case.theta_C0)
    plant = plant_from_parameters(values, 'vsac')
    system = laws.CmgSystem('vsac', spacecraft=vsac_spacecraft_from_parameters(values))
    steering = laws.steering_law_from_parameters(values, system)
    controller = laws.control_laws_from_parameters(values)[GAINS_SLEW]
    dt = values['step_period']
    q_hold, q = plant.state.q_BN.copy(), []
    for k in range(steps + 1):
        s = plant.state
        q.append(s.q_BN.copy())
        if k == steps:
            break
        q_r = case.target if k >= target_step else q_hold
        u_r = controller.control_torque(s.q_BN, q_r, s.omega_BN_B, np.zeros(3), np.zeros(3))
        position, velocity = joint_values(s)
        command = steering.command(u_r, s.omega_BN_B, np.array(position), np.zeros(0),
                                   round(s.t / dt) * dt, np.array(velocity))
        plant.step(command.theta_dot)
    return np.array(q), plant


@pytest.mark.parametrize('number', [4, 5])
def test_node_path_from_vsac_yaml_equals_run_case(number):
    """vsac.param.yaml + package defaults are the Sec. 5.2.2 numbers of run_case."""
    case = TABLE_5_4[number]
    q, plant = _node_path_run(case, 300, target_step=3)
    run = run_case(case, duration=3.0, target_step=3)
    # the hinge command is a rate (theta_V_dot + a dt) turned back into a: round-off only
    np.testing.assert_allclose(q, run.q_BN, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plant.state.theta_C, run.theta_C[-1], rtol=0, atol=1e-12)
    # the comparison can fail: the target adopted one period earlier changes the run
    other = run_case(case, duration=3.0, target_step=2)
    assert np.max(np.abs(other.q_BN - run.q_BN)) > 1e-7


def test_run_case_holds_the_initial_attitude_before_target_step():
    run = run_case(1, duration=0.5, target_step=20)
    np.testing.assert_array_equal(run.q_BN[:21], np.tile([0.0, 0.0, 0.0, 1.0], (21, 1)))
    assert np.all(run.theta_V_ddot[:20] == 0.0) and np.any(run.theta_V_ddot[20] != 0.0)
    with pytest.raises(ValueError, match='target_step'):
        run_case(1, duration=0.1, target_step=-1)
