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
"""VSAC + SGCMG multibody model, Eqs. (5.3), (A.22)-(A.25), and its plant."""

from cmg_dynamics.attitude import dcm_from_quat, quat_derivative
from cmg_dynamics.multibody import (HIBARI_WHEEL_MOMENTUM, VsacPlant, VsacPlantConfig,
                                    VsacSpacecraft)
import numpy as np
import pytest
from scipy.integrate import solve_ivp

SC = VsacSpacecraft.hibari()
LIMIT = np.pi / 2
DT = 0.01


def momentum_from_bodies(sc, theta_V, theta_V_dot, theta_C, omega, step=1e-6):
    """
    Return L_g of Eq. (A.22) body by body, independent of the H-matrix code.

    Positions and frames come from the geometry only; their rates relative to
    frame 0 are central differences along theta_V_dot, then
    v_b = r_b_dot + omega x r_b and omega_b = omega + vee(R_dot R^T).
    """
    theta_V = np.asarray(theta_V, dtype=float)
    theta_V_dot = np.asarray(theta_V_dot, dtype=float)
    r, R = sc.body_poses(theta_V)
    r_p, R_p = sc.body_poses(theta_V + step * theta_V_dot)
    r_m, R_m = sc.body_poses(theta_V - step * theta_V_dot)
    r_dot = (r_p - r_m) / (2.0 * step)
    R_dot = (R_p - R_m) / (2.0 * step)
    inertias = sc.body_inertias(theta_V)
    r_g = sc.masses @ r / sc.total_mass
    L = np.zeros(3)
    for b in range(9):
        w_rel = R_dot[b] @ R[b].T
        omega_b = omega + np.array([w_rel[2, 1], w_rel[0, 2], w_rel[1, 0]])
        v_b = r_dot[b] + np.cross(omega, r[b])
        L += inertias[b] @ omega_b + sc.masses[b] * np.cross(r[b] - r_g, v_b)
    return L + sc.cmg.momentum(theta_C)


def segment_commands(seg):
    """
    Return (hinge accelerations, gimbal rates) held over the 1 s segment ``seg``.

    Hinge k follows s_k a_k (+1, -1, -1, +1) with segments of 1 or 2 s, which
    brings it back to its start angle with zero rate every 4 or 8 s (excursion
    at most 4 a_k); gimbal rates are random in [-1, 1] rad/s.
    """
    pattern = (1.0, -1.0, -1.0, 1.0)
    scale, sign = (1, 2, 1, 2), (1.0, -1.0, -1.0, 1.0)
    amplitude = (0.4, 0.1, 0.3, 0.08)
    acc = np.array([s * a * pattern[(seg // n) % 4] for n, s, a in zip(scale, sign, amplitude)])
    return acc, np.random.default_rng(seg).uniform(-1.0, 1.0, 4)


def test_constants_of_table_5_2():
    assert HIBARI_WHEEL_MOMENTUM == pytest.approx(0.05270, abs=5e-6)
    assert SC.cmg.skew_angle == pytest.approx(np.arctan(np.sqrt(2.0)), abs=1e-15)
    assert SC.total_mass == pytest.approx(45.0, abs=1e-12)
    assert SC.masses[1:3] == pytest.approx([1.25, 1.5], abs=1e-12)


def test_inertia_at_rest_is_table_4_3_J_and_mass_45_kg():
    H_omega, H_thetaV = SC.momentum_matrices(np.zeros(4))
    np.testing.assert_allclose(H_omega, np.diag([3.584, 3.584, 6.121]), atol=5e-4)
    # the exact numbers of the reconstruction (digest II.4): 3.58428..., 6.12087...
    h = 0.215
    i_xx = (34 * 0.43 ** 2 / 6 + 2 * 0.02 + 2 * (1.25 * 0.16 / 12 + 1.25 * (h + 0.2) ** 2
                                                 + 0.02 + 1.5 * (h + 0.6) ** 2))
    i_zz = 34 * 0.43 ** 2 / 6 + 4 * (1.25 * 0.16 / 12 + 1.25 * (h + 0.2) ** 2
                                     + 1.5 * 0.16 / 6 + 1.5 * (h + 0.6) ** 2)
    np.testing.assert_allclose(np.diag(H_omega), [i_xx, i_xx, i_zz], rtol=1e-13)
    np.testing.assert_allclose(SC.center_of_mass(np.zeros(4)), 0.0, atol=1e-15)


def test_vsac_cannot_torque_about_z_at_rest():
    _, H_thetaV = SC.momentum_matrices(np.zeros(4))
    np.testing.assert_allclose(H_thetaV[2], 0.0, atol=1e-15)
    # the hinge axes e_i = u_i x z for rods along +X, +Y, -X, -Y
    np.testing.assert_allclose(SC.hinge_axes, [[0, -1, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0]],
                               atol=1e-15)


@pytest.mark.parametrize('fold', [np.pi / 2, -np.pi / 2])
def test_folding_all_paddles_90_deg_lowers_izz_to_1_636(fold):
    H_omega = SC.inertia(np.full(4, fold))
    h = 0.215
    # rod along Z at radius h (own inertia about its axis 0) + paddle in the e-z plane
    expected = 34 * 0.43 ** 2 / 6 + 4 * (1.25 * h ** 2 + 1.5 * 0.16 / 12 + 1.5 * h ** 2)
    assert H_omega[2, 2] == pytest.approx(expected, rel=1e-13)
    assert H_omega[2, 2] == pytest.approx(1.6362, abs=1e-4)
    assert H_omega[2, 2] < SC.inertia(np.zeros(4))[2, 2] - 4.4
    np.testing.assert_allclose(H_omega, H_omega.T, atol=1e-15)


@pytest.mark.parametrize('seed', range(4))
def test_closed_form_equals_literal_sums_eqs_a24_a25(seed):
    theta = np.random.default_rng(seed).uniform(-LIMIT, LIMIT, 4)
    H_omega, H_thetaV = SC.momentum_matrices(theta)
    ref_omega, ref_thetaV = SC.momentum_matrices_reference(theta)
    np.testing.assert_allclose(H_omega, ref_omega, atol=1e-14)
    np.testing.assert_allclose(H_thetaV, ref_thetaV, atol=1e-14)
    np.testing.assert_allclose(H_omega, H_omega.T, atol=1e-15)
    assert np.min(np.linalg.eigvalsh(H_omega)) > 1.0


@pytest.mark.parametrize('seed', range(4))
def test_H_thetaV_columns_are_finite_difference_of_total_momentum(seed):
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-LIMIT, LIMIT, 4)
    _, H_thetaV = SC.momentum_matrices(theta)
    for k in range(4):
        column = momentum_from_bodies(SC, theta, np.eye(4)[k], np.zeros(4), np.zeros(3))
        # remove h_c(0) so only the hinge-rate part is left
        column -= SC.cmg.momentum(np.zeros(4))
        np.testing.assert_allclose(H_thetaV[:, k], column, atol=1e-9)
    omega = rng.normal(size=3)
    theta_dot = rng.normal(size=4)
    theta_C = rng.uniform(-np.pi, np.pi, 4)
    np.testing.assert_allclose(SC.momentum(theta, theta_dot, theta_C, omega),
                               momentum_from_bodies(SC, theta, theta_dot, theta_C, omega),
                               atol=1e-9)


@pytest.mark.parametrize('seed', range(3))
def test_fast_body_rate_equals_solved_eq_5_3(seed):
    rng = np.random.default_rng(seed)
    theta, rate = rng.uniform(-LIMIT, LIMIT, 4), rng.normal(size=4)
    theta_C, L_g = rng.uniform(-np.pi, np.pi, 4), rng.normal(size=3)
    omega = SC.body_rate(theta, rate, theta_C, L_g)
    np.testing.assert_allclose(SC.body_rate_fast(theta.tolist(), rate.tolist(),
                                                 theta_C.tolist(), tuple(L_g)), omega,
                               atol=1e-14)
    np.testing.assert_allclose(SC.momentum(theta, rate, theta_C, omega), L_g, atol=1e-14)
    # zero momentum: omega = -H_omega^{-1} (H_thetaV theta_V_dot + h_c), Sec. 5.2.2
    H_omega, H_thetaV = SC.momentum_matrices(theta)
    np.testing.assert_allclose(SC.body_rate(theta, rate, theta_C),
                               -np.linalg.solve(H_omega, H_thetaV @ rate
                                                + SC.cmg.momentum(theta_C)), atol=1e-15)


@pytest.mark.parametrize('L_N', [np.zeros(3), np.array([0.05, -0.03, 0.02])])
def test_momentum_conserved_60_s_arbitrary_hinge_and_gimbal_motion(L_N):
    plant = VsacPlant(VsacPlantConfig(SC, DT), inertial_momentum=L_N)
    state = plant.initial_state(theta_V=[0.1, -0.2, 0.0, 0.3], theta_C=[0.3, -1.0, 2.0, 0.5])
    plant.reset(state, L_N)
    worst = 0.0
    for k in range(6000):
        acc, rates = segment_commands(k // 100)
        report = plant.step(acc, rates)
        assert report.hinge_stops == 0 and not report.rejected
        if k % 50 == 49:
            s = plant.state
            L_body = momentum_from_bodies(SC, s.theta_V, s.theta_V_dot, s.theta_C, s.omega_BN_B)
            worst = max(worst, np.max(np.abs(dcm_from_quat(s.q_BN).T @ L_body - L_N)))
    assert worst <= 1e-9
    assert np.max(np.abs(plant.momentum_inertial() - L_N)) <= 1e-12
    assert np.max(np.abs(plant.state.theta_V)) > 0.3          # the hinges really moved
    assert np.linalg.norm(plant.state.omega_BN_B) > 1e-3


def test_plant_attitude_matches_euler_equation_integration():
    """Integrate dL_g/dt|_B + omega x L_g = 0 with omega as a state; compare with the plant."""
    L_N = np.array([0.02, 0.01, -0.03])
    plant = VsacPlant(VsacPlantConfig(SC, DT), inertial_momentum=L_N)
    theta_C0 = np.array([0.3, -1.0, 2.0, 0.5])
    plant.reset(plant.initial_state(theta_C=theta_C0), L_N)
    step = 1e-6

    def rhs(_, x, acc, rates):
        q, w, th, thd, tc = x[:4], x[4:7], x[7:11], x[11:15], x[15:19]
        H_omega, H_thetaV = SC.momentum_matrices(th)
        Hp, Htp = SC.momentum_matrices(th + step * thd)
        Hm, Htm = SC.momentum_matrices(th - step * thd)
        h_c, A = SC.cmg.momentum_and_jacobian(tc)
        L = H_omega @ w + H_thetaV @ thd + h_c
        rhs_w = (-np.cross(w, L) - (Hp - Hm) / (2 * step) @ w
                 - (Htp - Htm) / (2 * step) @ thd - H_thetaV @ acc - A @ rates)
        return np.concatenate([quat_derivative(q, w), np.linalg.solve(H_omega, rhs_w),
                               thd, acc, rates])

    x = np.concatenate([plant.state.q_BN, plant.state.omega_BN_B, np.zeros(8), theta_C0])
    for seg in range(20):
        acc, rates = segment_commands(seg)
        sol = solve_ivp(rhs, (0.0, 1.0), x, args=(acc, rates), method='DOP853',
                        rtol=1e-11, atol=1e-13)
        x = sol.y[:, -1]
        for _ in range(100):
            plant.step(acc, rates)
        s = plant.state
        L_ode = dcm_from_quat(x[:4]).T @ SC.momentum(x[7:11], x[11:15], x[15:19], x[4:7])
        np.testing.assert_allclose(L_ode, L_N, atol=1e-9)
        np.testing.assert_allclose(s.theta_V, x[7:11], atol=1e-12)
        np.testing.assert_allclose(s.q_BN * np.sign(s.q_BN[3] * x[3]), x[:4], atol=1e-9)
        np.testing.assert_allclose(s.omega_BN_B, x[4:7], atol=1e-9)


def test_hard_stop_holds_the_hinge_and_conserves_momentum():
    plant = VsacPlant(VsacPlantConfig(SC, DT))
    plant.reset(plant.initial_state(theta_V=[1.5, -1.5, 0.0, 0.0]))
    stops = 0
    for _ in range(200):
        report = plant.step([2.0, -2.0, 0.0, 0.0], np.zeros(4))
        stops += report.hinge_stops
        assert np.all(np.abs(plant.state.theta_V) <= LIMIT)
    s = plant.state
    assert stops == 2
    np.testing.assert_array_equal(s.theta_V[:2], [LIMIT, -LIMIT])
    np.testing.assert_array_equal(s.theta_V_dot[:2], 0.0)
    np.testing.assert_array_equal(s.theta_V_ddot[:2], 0.0)
    assert plant.counts['max_impact_speed'] == pytest.approx(np.sqrt(2 * 2.0 * (LIMIT - 1.5)),
                                                             rel=1e-6)
    np.testing.assert_allclose(s.omega_BN_B, 0.0, atol=1e-15)   # at rest again
    assert np.max(np.abs(plant.momentum_inertial())) < 1e-15
    # pulling away from the stop is allowed
    plant.step([-1.0, 1.0, 0.0, 0.0], np.zeros(4))
    assert plant.state.theta_V[0] < LIMIT and plant.state.theta_V[1] > -LIMIT


def test_hard_stop_inside_a_period_splits_the_step():
    plant = VsacPlant(VsacPlantConfig(SC, 0.5))
    plant.reset(plant.initial_state(theta_V=[LIMIT - 0.01, 0, 0, 0],
                                    theta_V_dot=[0.1, 0, 0, 0]))
    report = plant.step(np.zeros(4), np.zeros(4))          # hits at t = 0.1 s of 0.5 s
    assert report.hinge_stops == 1 and report.impact_speed == pytest.approx(0.1)
    s = plant.state
    assert s.theta_V[0] == LIMIT and s.theta_V_dot[0] == 0.0
    # the body turned only while the hinge moved: omega = -H^-1 H_thetaV theta_dot for 0.1 s
    H_omega, H_thetaV = SC.momentum_matrices(np.array([LIMIT - 0.005, 0, 0, 0]))
    turn = -np.linalg.solve(H_omega, H_thetaV[:, 0] * 0.1) * 0.1
    np.testing.assert_allclose(2 * s.q_BN[:3], turn, rtol=2e-2, atol=1e-7)


def test_non_finite_command_is_rejected_and_the_safe_command_stops_the_hinges():
    plant = VsacPlant(VsacPlantConfig(SC, DT, max_hinge_acceleration=0.5))
    plant.reset(plant.initial_state(theta_V_dot=[0.1, -0.1, 0.05, 0.0],
                                    theta_C=[0.1, 0.2, 0.3, 0.4]))
    theta_C = plant.state.theta_C.copy()
    for bad in ([np.nan, 0, 0, 0], [0, 0, 0]):
        report = plant.step(bad, np.zeros(4))
        assert report.rejected
    report = plant.step(np.zeros(4), [0.0, np.inf, 0.0, 0.0])
    assert report.rejected and plant.counts['rejected'] == 3
    for _ in range(30):
        plant.step([np.nan] * 4, [np.nan] * 4)
    s = plant.state
    np.testing.assert_array_equal(s.theta_V_dot, 0.0)
    np.testing.assert_array_equal(s.theta_C, theta_C)
    assert np.all(np.isfinite(s.q_BN)) and np.all(np.isfinite(s.omega_BN_B))


def test_configured_rate_and_acceleration_limits_are_enforced():
    cfg = VsacPlantConfig(SC, DT, max_hinge_rate=np.pi / 18, max_hinge_acceleration=np.pi / 6,
                          max_gimbal_rate=1.0, max_gimbal_acceleration=1.0)
    plant = VsacPlant(cfg)
    for _ in range(200):
        report = plant.step([10.0, -10.0, 0.1, 0.0], [5.0, -5.0, 0.5, 0.0])
        s = plant.state
        assert np.all(np.abs(s.theta_V_dot) <= np.pi / 18 + 1e-15)
        assert np.all(np.abs(s.theta_V_ddot) <= np.pi / 6 + 1e-15)
        assert np.all(np.abs(s.theta_C_dot) <= 1.0 + 1e-15)
    # after 2 s all three moving hinges ride the rate limit (0.1 rad/s^2 reaches it at 1.75 s)
    assert report.hinge_saturated == 3 and plant.counts['gimbal_saturated'] > 0
    np.testing.assert_allclose(s.theta_V_dot, [np.pi / 18, -np.pi / 18, np.pi / 18, 0.0],
                               atol=1e-15)
    np.testing.assert_allclose(s.theta_C_dot, [1.0, -1.0, 0.5, 0.0], atol=1e-15)


def test_invalid_configuration_and_state_are_rejected():
    with pytest.raises(ValueError, match='step_period'):
        VsacPlantConfig(SC, 0.0)
    with pytest.raises(ValueError, match='max_hinge_rate'):
        VsacPlantConfig(SC, DT, max_hinge_rate=-1.0)
    with pytest.raises(ValueError, match='rod_azimuths'):
        VsacSpacecraft(0.43, 34.0, 0.4, 3.125, 0.4, 1.5, (0.0, 1.0), np.pi / 2, SC.cmg)
    with pytest.raises(ValueError, match='paddle_mass'):
        VsacSpacecraft(0.43, 34.0, 0.4, 3.125, 0.4, -1.5, (0, 1, 2, 3), np.pi / 2, SC.cmg)
    plant = VsacPlant(VsacPlantConfig(SC, DT))
    with pytest.raises(ValueError, match='outside'):
        plant.reset(plant.initial_state(theta_V=[2.0, 0, 0, 0]))
    with pytest.raises(ValueError, match='theta_C'):
        plant.reset(plant.initial_state(theta_C=[np.nan, 0, 0, 0]))
    with pytest.raises(ValueError, match='inertial_momentum'):
        plant.reset(None, [0.0, np.nan, 0.0])


def vsac_values(**overrides):
    """Return the flat plant parameters of a vsac (package YAML defaults + overrides)."""
    from cmg_dynamics.ros_node import package_defaults
    values = package_defaults(('cmg_dynamics', 'spacecraft.param.yaml'),
                              ('cmg_dynamics', 'plant.param.yaml'))
    values.update({'cmg.type': 'vsac', 'cmg.wheel_momentum': HIBARI_WHEEL_MOMENTUM,
                   'cmg.max_gimbal_rate': np.inf, 'cmg.max_gimbal_acceleration': np.inf})
    values.update(overrides)
    return values


def test_vsac_plant_from_parameters_is_the_table_5_1_plant_with_zero_momentum():
    from cmg_dynamics.multibody import vsac_plant_from_parameters
    theta_C = [np.pi / 3, -0.19, np.pi / 3, -0.19]
    plant = vsac_plant_from_parameters(vsac_values(**{'initial.gimbal_angles': theta_C}))
    np.testing.assert_array_equal(plant.config.spacecraft.inertia(np.zeros(4)),
                                  SC.inertia(np.zeros(4)))
    assert plant.config.max_hinge_rate == np.inf and plant.config.step_period == 0.01
    # zero total momentum: the body turns against h_c(theta_C(0)), Eq. (5.3)
    np.testing.assert_allclose(plant.momentum_body(), 0.0, atol=1e-15)
    assert np.linalg.norm(plant.state.omega_BN_B) > 1e-3
    folded = vsac_plant_from_parameters(vsac_values(**{
        'initial.hinge_angles': [LIMIT, -LIMIT, LIMIT, -LIMIT]}))
    assert folded.config.spacecraft.inertia(folded.state.theta_V)[2, 2] == pytest.approx(
        1.6362, abs=1e-4)


@pytest.mark.parametrize('name, value, message', [
    ('initial.hinge_angles', [0.0, 1.6, 0.0, 0.0], "within +-'vsac.hinge_limit'"),
    ('initial.hinge_rates', [0.0, np.nan, 0.0, 0.0], 'must be 4 finite numbers'),
    ('vsac.max_hinge_acceleration', 0.0, '> 0 (.inf for no limit)'),
    ('cmg.max_gimbal_rate', np.nan, '> 0 (.inf for no limit)'),
    ('vsac.hinge_limit', -1.0, 'finite number > 0'),
    ('vsac.rod_azimuths', [0.0, 1.0], 'must be 4 finite numbers'),
    ('initial.inertial_momentum', [0.0, 0.0], 'must be 3 finite numbers'),
    ('integration_substeps', 0, 'integer >= 1'),
])
def test_vsac_plant_parameters_are_validated_naming_the_parameter(name, value, message):
    from cmg_dynamics.multibody import vsac_plant_from_parameters
    with pytest.raises(ValueError, match=f"parameter '{name}'") as error:
        vsac_plant_from_parameters(vsac_values(**{name: value}))
    assert message in str(error.value)


def test_vsac_joint_command_is_the_hinge_rate_at_the_end_of_the_period():
    from cmg_dynamics.multibody import vsac_plant_from_parameters
    from cmg_dynamics.plants import joint_names, joint_values, VsacJointPlant
    plant = VsacJointPlant(vsac_plant_from_parameters(vsac_values()))
    assert joint_names('vsac', 8) == ['hinge1', 'hinge2', 'hinge3', 'hinge4',
                                      'cmg1', 'cmg2', 'cmg3', 'cmg4']
    rates = [0.01, -0.02, 0.0, 0.03, 0.1, -0.1, 0.2, 0.0]
    report = plant.step(rates)
    assert not report.rejected
    position, velocity = joint_values(plant.state)
    np.testing.assert_allclose(velocity, rates, rtol=0, atol=1e-17)
    np.testing.assert_allclose(position[:4], 0.5 * np.array(rates[:4]) * DT, atol=1e-17)
    h_before = plant.cmg_momentum()
    for bad in ([np.nan] * 8, [0.0] * 7):
        report = plant.step(bad)     # safe command: hinges stop, gimbals hold
        assert report.rejected
        np.testing.assert_array_equal(plant.state.theta_V_dot, 0.0)
        np.testing.assert_array_equal(plant.cmg_momentum(), h_before)
    np.testing.assert_allclose(plant.inertial_momentum(), 0.0, atol=1e-15)
