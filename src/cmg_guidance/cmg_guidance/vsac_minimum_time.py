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
"""
Minimum-time slews of the VSAC + SGCMG spacecraft by the CPS method, Sec. 5.3.

Equation numbers refer to S. Kawajiri, "Kinematics-Based Attitude Control of a
Spacecraft with Control Moment Gyros", doctoral thesis, Tokyo Tech, 2018.

The zero-momentum, rest-to-rest problem (5.14)-(5.22) of the Hibari-like
spacecraft (:class:`cmg_dynamics.multibody.VsacSpacecraft`) with four VSAC
hinges and a pyramid of four SGCMGs, transcribed as in Eqs. (5.23)-(5.38) with
:class:`cmg_guidance.cps.ChebyshevBasis` and solved by IPOPT through CasADi. It
follows :mod:`cmg_guidance.minimum_time` (chapter 4) step by step: the same
lifted node variables, the same 'nodes' / 'dense' constraint points (exchange
loop), multistart, report and failure handling.

* :class:`VsacSlew` -- the problem data, Tables 5.5-5.6 (:meth:`VsacSlew.table_5_6`);
* :func:`momentum_matrices_casadi` -- H_omega(theta_V), H_thetaV(theta_V) of
  Eqs. (A.24)-(A.25) as CasADi expressions (the literal sums over the nine
  bodies, an independent cross-check of the closed form in ``multibody.py``);
* :class:`VsacSlewTranscription` -- the NLP, for the variants
  ``'vsac_cmg'`` (Sec. 5.3), ``'vsac_only'`` (gimbals held at 0, so the CMG
  momentum stays 0) and ``'cmg_only'`` (hinges held at 0, the shape of Fig. 5.1),
  the baselines of Fig. 5.23;
* :func:`multistart_vsac_slew`, :func:`plan_vsac_slew` -- several starts, then a
  flyable refinement;
* :meth:`VsacPlan.fly` -- the plan as feedforward (hinge accelerations and
  gimbal rates) through :class:`cmg_dynamics.multibody.VsacPlant`.

Notes
-----
* Departures from the thesis (each equivalent at the optimum), as in chapter 4:

  - the limits (5.33)-(5.37) are written in the linear form
    |Phi_i b| <= theta_Vmax, |Phi_dot_i b| <= v t_f / 2, |Phi_ddot_i b| <= a t_f^2 / 4
    (non-strict, ambiguity 18) instead of the squared form;
  - the hinge and gimbal angles are Phi b_l and Phi c_m in rad (the thesis
    scales them by theta_Vmax (5.24) and theta_dot_Cmax (5.25));
  - the kinematic constraint (5.29) is multiplied by t_f / 2 and divided by
    :data:`MOMENTUM_SCALE` (same roots, no 1/t_f);
  - the thesis used MATLAB ``fmincon`` (interior point); here IPOPT.

* The flyable ('dense') formulation tightens (5.33) to
  |theta_V| <= theta_Vmax - :data:`FLYABLE_HINGE_ANGLE_MARGIN` (0.5 deg) at the
  nodes and on the check grid: +-theta_Vmax is a hard stop of the plant, and a
  plan that rides it exactly is clipped by the zero-order-hold flight (the
  plant's hinge angle differs from the polynomial by O(dt^2) between samples).
  The 'nodes' formulation keeps the thesis bound theta_Vmax.

* (5.33) runs over i = 2..N (the final hinge angle is free but bounded) and the
  rate/acceleration limits over the interior nodes i = 2..N-1 (ambiguity 28).
* ``'vsac_only'`` / ``'cmg_only'`` drop the gimbal / hinge coefficients from
  the NLP; their plans carry zero coefficients for the missing joints.
* With Table 5.6 as printed the optima are about 10 % slower than Tables 5.7-5.8;
  with the gimbal-acceleration limit (5.37) inactive they agree within 3 % in 13 of
  the 16 cases (the gap study in ``docs/chapter5_minimum_time.md``). The default
  keeps the printed limit.
* The geometry and rod numbering are those of ``multibody.py`` (rods 1..4 at
  azimuth 0, 90, 180, 270 deg); H_omega(0) = diag(3.584, 3.584, 6.121) kg m^2,
  Table 4.3's J, so ``'cmg_only'`` is the chapter-4 problem on the Table 5.5 axes.

"""

from dataclasses import dataclass, field
import math
import time

import casadi as ca
from cmg_dynamics.attitude import error_angle, quat_from_axis_angle
from cmg_dynamics.multibody import NUM_HINGES, VsacPlant, VsacPlantConfig, VsacSpacecraft
from cmg_guidance.cps import chebyshev_matrices, ChebyshevBasis
from cmg_guidance.minimum_time import (
    _verdict, _violation, CONSTRAINT_POINTS, DEFAULT_IPOPT_OPTIONS, mrp_kinematics_matrix_casadi,
    MultistartResult, pyramid_momentum_casadi, random_gimbal_perturbation, SolverReport,
    WARM_START_OPTIONS)
import numpy as np

VARIANTS = ('vsac_cmg', 'vsac_only', 'cmg_only')
#: Momentum unit of the scaled kinematic residual (5.29) [N m s] (about h_W of Table 5.6).
MOMENTUM_SCALE = 0.1
#: Accepted relative excess of |theta_V| over theta_Vmax on the 'dense' check grid [-]
#: (the +-90 deg range is a hard stop of the plant, unlike the rate limits).
HINGE_ANGLE_TOLERANCE = 1e-6
#: Hinge-angle margin of the flyable ('dense') formulation [rad]: its plans keep
#: |theta_V| <= theta_Vmax - margin, so the ZOH feedforward never touches the plant's
#: +-theta_Vmax hard stop (a plan riding the stop ends off target). 'nodes' keeps 0 (5.33).
FLYABLE_HINGE_ANGLE_MARGIN = float(np.deg2rad(0.5))
#: Table 5.6 wheel momentum h_W [N m s] (the feedback study uses 0.0527, ambiguity 23).
TABLE_5_6_WHEEL_MOMENTUM = 0.086
#: Eigen angles phi_r of Cases iS and iL [rad], Sec. 5.3.3.
SLEW_ANGLES = {'S': np.deg2rad(30.0), 'L': np.deg2rad(90.0)}
#: Table 5.5 (azimuth phi, elevation psi) of the target axis [deg], Cases 1-8.
TABLE_5_5_DIRECTIONS = {1: (45.0, 0.0), 2: (0.0, 0.0), 3: (22.5, 0.0), 4: (22.5, 10.0),
                        5: (22.5, 30.0), 6: (22.5, 60.0), 7: (22.5, 80.0), 8: (22.5, 90.0)}
#: Table 5.7, t_f of Cases 1S-8S [s].
TABLE_5_7 = {1: 3.82, 2: 4.53, 3: 4.39, 4: 4.39, 5: 6.12, 6: 9.51, 7: 8.74, 8: 8.78}
#: Table 5.8, t_f of Cases 1L-8L [s].
TABLE_5_8 = {1: 11.0, 2: 11.3, 3: 11.2, 4: 10.9, 5: 11.6, 6: 14.0, 7: 16.5, 8: 15.0}
#: VSAC-only times quoted in the Sec. 5.3.3 text [s] (and "9.1 s with CMG" for 4S).
TEXT_VSAC_ONLY = {'1S': 5.0, '4S': 16.7}
#: Sec. 5.3.3 averages of t_f(VSAC + CMG) / t_f(VSAC only): Cases 5S-8S and 1L-8L.
TEXT_AVERAGE_RATIOS = {'5S-8S': 0.111, '1L-8L': 0.105}


def table_5_5_axis(case):
    """
    Return e_r of Table 5.5, Case 1-8, from its azimuth and elevation.

    e = [cos psi cos phi, cos psi sin phi, sin psi]. This corrects the two
    misprints of the table (Case 5 x = 0.8081 -> 0.8001, Case 7 z = 0.9894 ->
    0.9848, ambiguity 24).

    Parameters
    ----------
    case : int
        1..8.

    Returns
    -------
    numpy.ndarray, shape (3,)
        Unit vector in the initial body frame [-].

    """
    if case not in TABLE_5_5_DIRECTIONS:
        raise ValueError(f'case must be 1..8, got {case!r}')
    phi, psi = np.deg2rad(TABLE_5_5_DIRECTIONS[case])
    return np.array([np.cos(psi) * np.cos(phi), np.cos(psi) * np.sin(phi), np.sin(psi)])


def thesis_time(case, size):
    """Return the thesis t_f of Case ``case`` ``size`` ('S': Table 5.7, 'L': 5.8) [s]."""
    return {'S': TABLE_5_7, 'L': TABLE_5_8}[size][case]


# --------------------------------------------------------------------------------------
# Problem definition
# --------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class VsacSlew:
    """
    Zero-momentum rest-to-rest slew of the VSAC + SGCMG spacecraft, Eqs. (5.14)-(5.22).

    The main body starts aligned with the inertial frame, sigma(0) = 0, and ends
    at sigma(t_f) = tan(phi_r/4) e_r (5.15); hinges start at 0 (5.18), at rest
    with zero acceleration at both ends (5.16), (5.19), their final angles are
    free; gimbals start and end at 0 at rest (5.17), (5.20).

    Attributes
    ----------
    spacecraft : VsacSpacecraft
        Geometry, masses and the SGCMG pyramid (its wheel momentum is h_W).
    euler_axis : numpy.ndarray, shape (3,)
        e_r (normalized here) [-].
    slew_angle : float
        phi_r [rad], in (0, pi].
    max_gimbal_rate, max_gimbal_acceleration : float
        theta_dot_Cmax [rad/s], theta_ddot_Cmax [rad/s^2], Eq. (5.22).
    max_hinge_angle, max_hinge_rate, max_hinge_acceleration : float
        theta_Vmax [rad], theta_dot_Vmax [rad/s], theta_ddot_Vmax [rad/s^2], Eq. (5.21).

    """

    spacecraft: VsacSpacecraft
    euler_axis: np.ndarray
    slew_angle: float
    max_gimbal_rate: float = 1.0
    max_gimbal_acceleration: float = 1.0
    max_hinge_angle: float = 0.5 * np.pi
    max_hinge_rate: float = np.pi / 18.0
    max_hinge_acceleration: float = np.pi / 6.0

    def __post_init__(self):
        if not isinstance(self.spacecraft, VsacSpacecraft):
            raise ValueError('spacecraft must be a VsacSpacecraft')
        cmg = self.spacecraft.cmg
        if cmg.size != 4 or cmg.skew_angle is None:
            raise ValueError('spacecraft.cmg must be a CmgArray.pyramid(...)')
        e = np.asarray(self.euler_axis, dtype=float).ravel()
        if e.shape != (3,) or not np.all(np.isfinite(e)) or np.linalg.norm(e) < 1e-9:
            raise ValueError(f'euler_axis must be a non-zero 3-vector, got {self.euler_axis!r}')
        if not (np.isfinite(self.slew_angle) and 0.0 < self.slew_angle <= np.pi):
            raise ValueError(f'slew_angle must be in (0, pi] rad, got {self.slew_angle}')
        for name in ('max_gimbal_rate', 'max_gimbal_acceleration', 'max_hinge_angle',
                     'max_hinge_rate', 'max_hinge_acceleration'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be a finite number > 0, got {value}')
            object.__setattr__(self, name, float(value))
        e = e / np.linalg.norm(e)
        e.setflags(write=False)
        object.__setattr__(self, 'euler_axis', e)
        object.__setattr__(self, 'slew_angle', float(self.slew_angle))

    @classmethod
    def table_5_6(cls, case, size, spacecraft=None):
        """
        Return Case ``case`` ``size`` of Sec. 5.3.3 with the Table 5.6 parameters.

        h_W = 0.086 N m s, theta_dot_Cmax = 1 rad/s, theta_ddot_Cmax = 1 rad/s^2,
        beta = atan(sqrt(2)), theta_Vmax = pi/2 rad, theta_dot_Vmax = pi/18 rad/s,
        theta_ddot_Vmax = pi/6 rad/s^2; the axis of Table 5.5; phi_r = 30 deg
        ('S') or 90 deg ('L').

        Parameters
        ----------
        case : int
            1..8 (Table 5.5).
        size : {'S', 'L'}
            Eigen angle 30 or 90 deg.
        spacecraft : VsacSpacecraft, optional
            Default ``VsacSpacecraft.hibari(wheel_momentum=0.086)``.

        """
        if size not in SLEW_ANGLES:
            raise ValueError(f"size must be 'S' or 'L', got {size!r}")
        if spacecraft is None:
            spacecraft = VsacSpacecraft.hibari(wheel_momentum=TABLE_5_6_WHEEL_MOMENTUM)
        return cls(spacecraft, table_5_5_axis(case), SLEW_ANGLES[size])

    @property
    def target_quaternion(self):
        """Return q_r = [e_r sin(phi_r/2); cos(phi_r/2)] [-]."""
        return quat_from_axis_angle(self.euler_axis, self.slew_angle)

    @property
    def target_mrp(self):
        """Return sigma(t_f) = tan(phi_r / 4) e_r, Eq. (5.15) [-]."""
        return np.tan(0.25 * self.slew_angle) * self.euler_axis


def _spacecraft_key(spacecraft):
    """Return the geometry/mass data that a transcription bakes into its NLP."""
    return (spacecraft.body_side, spacecraft.body_mass, spacecraft.rod_length,
            spacecraft.rod_linear_density, spacecraft.paddle_side, spacecraft.paddle_mass,
            tuple(spacecraft.rod_azimuths))


def momentum_matrices_casadi(spacecraft, theta_V):
    """
    Return H_omega(theta_V), H_thetaV(theta_V) of Eqs. (A.24)-(A.25) as CasADi matrices.

    The literal sums over the nine bodies of Fig. 5.1 (main body 0, rod 2i - 1,
    paddle 2i), with the geometry of ``multibody.py``: hinge i at p_i = (d0/2) u_i,
    axis e_i = u_i x z, u_i' = cos(theta_Vi) u_i + sin(theta_Vi) z,
    n_i' = -sin(theta_Vi) u_i + cos(theta_Vi) z; rod COM p_i + (d1/2) u_i', paddle
    COM p_i + (d1 + d2/2) u_i'; body inertias I_x e e^T + I_y u'u'^T + I_z n'n'^T
    with the Table 5.1 principal values.

        H_omega  = sum_b (I_b - m_b r~_gb r~_0b),
        H_thetaV[:, i] = sum_{b in arm i} (I_b e_i + m_b r~_gb (e_i x (r_b - p_i))).

    Parameters
    ----------
    spacecraft : VsacSpacecraft
        Geometry and masses (numbers baked into the expressions).
    theta_V : casadi.SX or casadi.MX or sequence, length 4
        Hinge angles [rad].

    Returns
    -------
    H_omega : casadi.SX or casadi.MX, shape (3, 3)
        [kg m^2].
    H_thetaV : casadi.SX or casadi.MX, shape (3, 4)
        [kg m^2].

    """
    sc = spacecraft
    z = ca.DM([0.0, 0.0, 1.0])
    m_rod = sc.rod_linear_density * sc.rod_length
    m_pad = sc.paddle_mass
    # principal inertias about (X = e, Y = u', Z = n'), Table 5.1
    rod_i = m_rod * sc.rod_length ** 2 / 12.0 * np.array([1.0, 0.0, 1.0])
    pad_i = m_pad * sc.paddle_side ** 2 / 12.0 * np.array([1.0, 1.0, 2.0])
    arms = ((m_rod, 0.5 * sc.rod_length, rod_i),
            (m_pad, sc.rod_length + 0.5 * sc.paddle_side, pad_i))
    bodies = []  # (mass, r_b, I_b, hinge index, lever r_b - p_i)
    for i in range(NUM_HINGES):
        a = sc.rod_azimuths[i]
        u = ca.DM([math.cos(a), math.sin(a), 0.0])
        e = ca.DM(np.cross([math.cos(a), math.sin(a), 0.0], [0.0, 0.0, 1.0]))
        p = 0.5 * sc.body_side * u
        c, s = ca.cos(theta_V[i]), ca.sin(theta_V[i])
        u_p = c * u + s * z
        n_p = -s * u + c * z
        for mass, offset, principal in arms:
            inertia = (principal[0] * (e @ e.T) + principal[1] * (u_p @ u_p.T)
                       + principal[2] * (n_p @ n_p.T))
            bodies.append((mass, p + offset * u_p, inertia, i, e, offset * u_p))
    total = sc.body_mass + sum(b[0] for b in bodies)
    r_g = sum(b[0] * b[1] for b in bodies) / total
    i_0 = sc.body_mass * sc.body_side ** 2 / 6.0
    # main body: r_0 = 0, so only its inertia and the - m0 r~_g0 r~_00 = 0 term
    H_omega = i_0 * ca.DM.eye(3)
    columns = [ca.DM.zeros(3, 1) for _ in range(NUM_HINGES)]
    for mass, r_b, inertia, i, e, lever in bodies:
        r_gb = r_b - r_g
        H_omega = H_omega + inertia - mass * ca.skew(r_gb) @ ca.skew(r_b)
        columns[i] = columns[i] + inertia @ e + mass * ca.cross(r_gb, ca.cross(e, lever))
    return H_omega, ca.horzcat(*columns)


# --------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class FlightResult:
    """
    A plan flown as feedforward through :class:`cmg_dynamics.multibody.VsacPlant`.

    Attributes
    ----------
    error_angle : float
        Eigen angle between the final attitude and q_r, Eq. (3.37) [rad].
    final_rate : float
        |omega| at the end [rad/s].
    final_hinge_angles, final_gimbal_angles : numpy.ndarray, shape (4,)
        [rad].
    planned_hinge_angles : numpy.ndarray, shape (4,)
        theta_V(t_f) of the plan [rad].
    momentum_drift : float
        Largest |L_N - L_N(0)| during the flight [N m s].
    counts : dict
        The plant's limit counters (saturations, hard stops).
    times, q_BN, theta_V, theta_C : numpy.ndarray
        Histories at the control instants, shapes (K,), (K, 4), (K, 4), (K, 4).

    """

    error_angle: float
    final_rate: float
    final_hinge_angles: np.ndarray
    final_gimbal_angles: np.ndarray
    planned_hinge_angles: np.ndarray
    momentum_drift: float
    counts: dict
    times: np.ndarray = field(repr=False)
    q_BN: np.ndarray = field(repr=False)
    theta_V: np.ndarray = field(repr=False)
    theta_C: np.ndarray = field(repr=False)


@dataclass(frozen=True, eq=False)
class VsacPlan:
    """
    CPS solution of the VSAC + SGCMG slew, Eqs. (5.23)-(5.28).

    sigma_j(t) = sum sigma_coefficients[k, j] T_k(t_hat), theta_Vl(t) =
    sum hinge_coefficients[k, l] T_k(t_hat), theta_Cm(t) = sum
    gimbal_coefficients[k, m] T_k(t_hat) (in rad), t_hat = 2 t / t_f - 1.

    Attributes
    ----------
    t_f : float
        Final (minimum) time [s].
    basis : ChebyshevBasis
        The transcription basis.
    sigma_coefficients : numpy.ndarray, shape (S, 3)
        MRP coefficients [-].
    hinge_coefficients, gimbal_coefficients : numpy.ndarray, shape (S, 4)
        [rad]; zero for the joints a variant holds still.
    problem : VsacSlew
        The slew.
    report : SolverReport
        What IPOPT did, and the independent feasibility verdict.
    constraint_points : str
        'nodes' (thesis) or 'dense' (flyable).
    variant : str
        One of :data:`VARIANTS`.
    multipliers : tuple or None
        IPOPT's (lam_x, lam_g) and their layout, to warm-start a refinement.

    """

    t_f: float
    basis: ChebyshevBasis
    sigma_coefficients: np.ndarray
    hinge_coefficients: np.ndarray
    gimbal_coefficients: np.ndarray
    problem: VsacSlew
    report: SolverReport
    constraint_points: str
    variant: str
    multipliers: object = field(default=None, repr=False)

    @property
    def success(self):
        """Return True if the solve succeeded and the plan is feasible."""
        return self.report.success

    @property
    def status(self):
        """Solver status text."""
        return self.report.status

    def _eval(self, coefficients, t, order):
        """Evaluate a series at t (held outside [0, t_f]; derivatives zero there)."""
        t = np.asarray(t, dtype=float)
        held = np.clip(t, 0.0, self.t_f)
        value = self.basis.evaluate(coefficients, self.t_f, held, order=order)
        if order:
            inside = ((t >= 0.0) & (t <= self.t_f)).astype(float)
            value = (inside[..., None] if np.ndim(t) else float(inside)) * value
        return value

    def sigma(self, t):
        """Return the planned MRP at t, Eq. (5.23), shape (K, 3) or (3,) [-]."""
        return self._eval(self.sigma_coefficients, t, 0)

    def quaternion(self, t):
        """Return the planned q^{B/N}(t) from sigma, Eq. (2.52) inverted [-]."""
        s = np.atleast_2d(self.sigma(t))
        ss = np.sum(s * s, axis=1, keepdims=True)
        q = np.hstack([2.0 * s, 1.0 - ss]) / (1.0 + ss)
        return q[0] if np.ndim(t) == 0 else q

    def theta_V(self, t, order=0):
        """Return the hinge angles (order 0), rates (1) or accelerations (2), Eq. (5.27)."""
        return self._eval(self.hinge_coefficients, t, order)

    def theta_C(self, t, order=0):
        """Return the gimbal angles (order 0), rates (1) or accelerations (2), Eq. (5.28)."""
        return self._eval(self.gimbal_coefficients, t, order)

    def body_rate(self, t):
        """
        Return omega(t) = -H_omega^{-1} (H_thetaV theta_V_dot + h_c), Eq. (5.14) solved.

        The rate the zero-momentum spacecraft really has when the joints follow
        the plan (Eq. 5.14 at every instant, not only at the nodes).

        """
        sc = self.problem.spacecraft
        tv, tvd, tc = (np.atleast_2d(x) for x in (self.theta_V(t), self.theta_V(t, 1),
                                                  self.theta_C(t)))
        omega = np.array([sc.body_rate(a, b, c) for a, b, c in zip(tv, tvd, tc)])
        return omega[0] if np.ndim(t) == 0 else omega

    def limit_excess(self, sample_period=0.01):
        """
        Return the largest |value| / limit of every limited quantity sampled at ``sample_period``.

        Returns
        -------
        dict
            Keys 'hinge_angle', 'hinge_rate', 'hinge_acceleration', 'gimbal_rate',
            'gimbal_acceleration' [-]; a plan is flyable within 2 % if all are <= 1.02.

        """
        p = self.problem
        t = np.append(np.arange(0.0, self.t_f, sample_period), self.t_f)
        values = {'hinge_angle': (self.theta_V(t), p.max_hinge_angle),
                  'hinge_rate': (self.theta_V(t, 1), p.max_hinge_rate),
                  'hinge_acceleration': (self.theta_V(t, 2), p.max_hinge_acceleration),
                  'gimbal_rate': (self.theta_C(t, 1), p.max_gimbal_rate),
                  'gimbal_acceleration': (self.theta_C(t, 2), p.max_gimbal_acceleration)}
        return {k: float(np.max(np.abs(v)) / lim) for k, (v, lim) in values.items()}

    def feedforward(self, step_period):
        """
        Return the zero-order-hold commands (hinge accelerations, gimbal rates) of the plan.

        Over [k dt, (k + 1) dt) the hinge acceleration is the mean planned one,
        (theta_V_dot(t_(k+1)) - theta_V_dot(t_k)) / dt, and the gimbal rate the mean
        (theta_C(t_(k+1)) - theta_C(t_k)) / dt: the plant's hinge rates and gimbal
        angles then match the plan at every control instant.

        Parameters
        ----------
        step_period : float
            dt [s].

        Returns
        -------
        hinge_accelerations : numpy.ndarray, shape (K, 4)
            [rad/s^2], K = ceil(t_f / dt).
        gimbal_rates : numpy.ndarray, shape (K, 4)
            [rad/s].

        """
        if not (np.isfinite(step_period) and step_period > 0.0):
            raise ValueError(f'step_period must be > 0 s, got {step_period}')
        n_steps = int(np.ceil(self.t_f / step_period - 1e-9))
        t = np.minimum(np.arange(n_steps + 1) * step_period, self.t_f)
        rate = self.theta_V(t, 1)
        rate[-1] = 0.0
        return (np.diff(rate, axis=0) / step_period,
                np.diff(self.theta_C(t), axis=0) / step_period)

    def fly(self, step_period=0.01, substeps=2, limit_margin=0.02, settle_steps=1):
        """
        Fly the plan as feedforward through :class:`VsacPlant` and measure the end error.

        The plant enforces the Table 5.6 limits (times ``1 + limit_margin``) and
        the +-theta_Vmax hard stop; no feedback acts.

        Parameters
        ----------
        step_period : float
            Control period dt [s] (0.01: 100 Hz).
        substeps : int
            RK4 steps per period for the attitude.
        limit_margin : float
            Relative margin of the plant's rate/acceleration limits [-].
        settle_steps : int
            Zero-command periods appended after the plan.

        Returns
        -------
        FlightResult

        """
        p = self.problem
        grow = 1.0 + limit_margin
        config = VsacPlantConfig(p.spacecraft, step_period, substeps,
                                 max_hinge_rate=grow * p.max_hinge_rate,
                                 max_hinge_acceleration=grow * p.max_hinge_acceleration,
                                 max_gimbal_rate=grow * p.max_gimbal_rate,
                                 max_gimbal_acceleration=grow * p.max_gimbal_acceleration)
        plant = VsacPlant(config)
        hinge_acc, gimbal_rate = self.feedforward(step_period)
        zeros = np.zeros((int(settle_steps), NUM_HINGES))
        hinge_acc = np.vstack([hinge_acc, zeros])
        gimbal_rate = np.vstack([gimbal_rate, zeros])
        L0 = plant.momentum_inertial()
        times, quats = [0.0], [plant.state.q_BN]
        tv, tc = [plant.state.theta_V], [plant.state.theta_C]
        drift = 0.0
        for acc, rate in zip(hinge_acc, gimbal_rate):
            plant.step(acc, rate)
            s = plant.state
            times.append(s.t)
            quats.append(s.q_BN)
            tv.append(s.theta_V)
            tc.append(s.theta_C)
            drift = max(drift, float(np.linalg.norm(plant.momentum_inertial() - L0)))
        s = plant.state
        return FlightResult(float(error_angle(s.q_BN, p.target_quaternion)),
                            float(np.linalg.norm(s.omega_BN_B)), s.theta_V.copy(),
                            s.theta_C.copy(), self.theta_V(self.t_f), drift,
                            dict(plant.counts), np.array(times), np.array(quats),
                            np.array(tv), np.array(tc))


@dataclass(frozen=True, eq=False)
class VsacSlewPlanResult:
    """
    Result of :func:`plan_vsac_slew`.

    Attributes
    ----------
    flyable : VsacPlan
        The 'dense' refinement of the best nodes-only plan; fly this one.
    nodes : MultistartResult
        The thesis-formulation multistart.

    """

    flyable: VsacPlan
    nodes: MultistartResult

    @property
    def success(self):
        """Return True if the flyable plan was found."""
        return self.flyable.success


# --------------------------------------------------------------------------------------
# Transcription
# --------------------------------------------------------------------------------------

def initial_guess(problem, basis, t_f_guess, hinge_perturbation=None,
                  gimbal_perturbation=None):
    """
    Return the thesis start of Sec. 5.3.2: the MRP cubic (4.17)-(4.21), b_l = c_m = 0.

    Parameters
    ----------
    problem : VsacSlew
        The slew.
    basis : ChebyshevBasis
        The transcription basis (N = S for an exact fit).
    t_f_guess : float
        Initial t_f [s].
    hinge_perturbation, gimbal_perturbation : numpy.ndarray, shape (S, 4), optional
        Added to b_l = 0 and c_m = 0 [rad].

    Returns
    -------
    tuple
        (t_f, sigma coefficients (S, 3), hinge coefficients (S, 4), gimbal
        coefficients (S, 4)).

    """
    tau = basis.node_times(1.0)
    cubic = 3.0 * tau ** 2 - 2.0 * tau ** 3
    sigma0 = np.linalg.lstsq(basis.Phi, np.outer(cubic, problem.target_mrp), rcond=None)[0]
    hinge0 = np.zeros((basis.n_terms, NUM_HINGES))
    gimbal0 = np.zeros((basis.n_terms, 4))
    if hinge_perturbation is not None:
        hinge0 = hinge0 + np.asarray(hinge_perturbation, dtype=float)
    if gimbal_perturbation is not None:
        gimbal0 = gimbal0 + np.asarray(gimbal_perturbation, dtype=float)
    return float(t_f_guess), sigma0, hinge0, gimbal0


class VsacSlewTranscription:
    """
    The CPS nonlinear program of Eqs. (5.23)-(5.38), built once and solved many times.

    Design variables: t_f, the MRP coefficients a_j (S x 3), the hinge
    coefficients b_l (S x 4, unless 'cmg_only') and the gimbal coefficients
    c_m (S x 4, unless 'vsac_only'), plus lifted node values (sigma_i,
    dsigma/dt_hat_i, the joint angles and the hinge rates dtheta_V/dt_hat_i) tied
    to the coefficients by linear equalities, as in
    :class:`cmg_guidance.minimum_time.PyramidSlewTranscription`.

    Constraints: (5.29) zero momentum at the N nodes,
    (t_f/2)[4/(1+sigma^2)^2 H_omega(theta_V) B^T sigma_dot + H_thetaV theta_V_dot
    + h_c(theta_C)] = 0 with the symbolic multibody matrices of
    :func:`momentum_matrices_casadi`; (5.30)-(5.32) boundary conditions (final
    hinge angle free); (5.33) |theta_V| <= theta_Vmax - ``hinge_angle_margin`` at
    i = 2..N; (5.34)-(5.37)
    rate/acceleration limits at the interior nodes (and, for 'dense', at the
    points added by the exchange loop: solve, sample on a check grid, add the
    local maxima above ``1 + dense_tolerance`` times a limit, re-solve warm).

    The spacecraft's geometry is baked into the NLP; the axis, angle, h_W,
    beta and limits are NLP parameters.

    Parameters
    ----------
    spacecraft : VsacSpacecraft, optional
        Geometry (default ``VsacSpacecraft.hibari(0.086)``).
    variant : {'vsac_cmg', 'vsac_only', 'cmg_only'}
        Which joints move.
    n_nodes, n_terms : int
        N and S (30 and 30 in Table 5.6).
    constraint_points : {'nodes', 'dense'}
        Where the limits hold.
    dense_points : int
        Size of the check grid for 'dense'.
    dense_tolerance : float
        Largest accepted relative excess on the check grid for 'dense' [-].
    max_extra_points : int
        Capacity of extra limit rows for 'dense'.
    max_rounds : int
        Largest number of re-solves of the exchange loop.
    solver_options : dict, optional
        CasADi/IPOPT options overriding ``DEFAULT_IPOPT_OPTIONS``.
    hinge_angle_margin : float, optional
        The hinge-angle bound is theta_Vmax - margin [rad]; default 0 for
        'nodes' (thesis, Eq. 5.33) and :data:`FLYABLE_HINGE_ANGLE_MARGIN` for 'dense'.

    """

    N_PARAMETERS = 10

    def __init__(self, spacecraft=None, variant='vsac_cmg', n_nodes=30, n_terms=30,
                 constraint_points='nodes', dense_points=3000, dense_tolerance=2e-3,
                 max_extra_points=480, max_rounds=20, solver_options=None,
                 hinge_angle_margin=None):
        if variant not in VARIANTS:
            raise ValueError(f'variant must be one of {VARIANTS}, got {variant!r}')
        if constraint_points not in CONSTRAINT_POINTS:
            raise ValueError(f'constraint_points must be one of {CONSTRAINT_POINTS}, '
                             f'got {constraint_points!r}')
        for name, value in (('dense_points', dense_points),
                            ('max_extra_points', max_extra_points), ('max_rounds', max_rounds)):
            if int(value) != value or value < 1:
                raise ValueError(f'{name} must be an integer >= 1, got {value}')
        if not (np.isfinite(dense_tolerance) and dense_tolerance >= 0.0):
            raise ValueError(f'dense_tolerance must be >= 0, got {dense_tolerance}')
        if hinge_angle_margin is None:
            hinge_angle_margin = (FLYABLE_HINGE_ANGLE_MARGIN if constraint_points == 'dense'
                                  else 0.0)
        if not (np.isfinite(hinge_angle_margin) and hinge_angle_margin >= 0.0):
            raise ValueError(f'hinge_angle_margin must be >= 0 rad, got {hinge_angle_margin}')
        self.hinge_angle_margin = float(hinge_angle_margin)
        if spacecraft is None:
            spacecraft = VsacSpacecraft.hibari(wheel_momentum=TABLE_5_6_WHEEL_MOMENTUM)
        if not isinstance(spacecraft, VsacSpacecraft):
            raise ValueError('spacecraft must be a VsacSpacecraft')
        self.spacecraft = spacecraft
        self.variant = variant
        self.basis = ChebyshevBasis(n_nodes, n_terms)
        self.constraint_points = constraint_points
        self.dense_points = int(dense_points)
        self.dense_tolerance = float(dense_tolerance)
        self.max_rounds = int(max_rounds)
        self.n_extra = int(max_extra_points) if constraint_points == 'dense' else 0
        self.n_hinges = 0 if variant == 'cmg_only' else NUM_HINGES
        self.n_gimbals = 0 if variant == 'vsac_only' else 4
        self._build(solver_options)

    def _build(self, solver_options):
        """Build the NLP, the IPOPT solvers and the check grid."""
        basis = self.basis
        N, S = basis.n_nodes, basis.n_terms
        nh, ng = self.n_hinges, self.n_gimbals
        nj = nh + ng
        n_extra = self.n_extra
        par = ca.SX.sym('p', self.N_PARAMETERS + n_extra * (S + nj + 3))
        target, h_w, beta = par[0:3], par[3], par[4]
        hinge_angle, hinge_rate, hinge_acc = par[5], par[6], par[7]
        gimbal_rate, gimbal_acc = par[8], par[9]
        k0 = self.N_PARAMETERS
        slot_rows = ca.reshape(par[k0:k0 + n_extra * S], n_extra, S)
        k1 = k0 + n_extra * S
        slot_select = ca.reshape(par[k1:k1 + n_extra * nj], n_extra, nj)
        k2 = k1 + n_extra * nj
        slot_angle = par[k2:k2 + n_extra]
        slot_rate = par[k2 + n_extra:k2 + 2 * n_extra]
        slot_acc = par[k2 + 2 * n_extra:k2 + 3 * n_extra]

        n_coef = 1 + (3 + nj) * S
        n_x = n_coef + (6 + nj + nh) * N
        x = ca.SX.sym('x', n_x)
        t_f = x[0]
        sig = ca.reshape(x[1:1 + 3 * S], S, 3)
        joints = ca.reshape(x[1 + 3 * S:n_coef], S, nj) if nj else None
        k = n_coef
        sigma_n = ca.reshape(x[k:k + 3 * N], N, 3)
        dsigma_n = ca.reshape(x[k + 3 * N:k + 6 * N], N, 3)
        k += 6 * N
        joint_n = ca.reshape(x[k:k + nj * N], N, nj)
        k += nj * N
        dhinge_n = ca.reshape(x[k:k + nh * N], N, nh) if nh else None
        Phi, Phi_dot, Phi_ddot = (ca.DM(m) for m in (basis.Phi, basis.Phi_dot, basis.Phi_ddot))
        lifting = [ca.vec(Phi @ sig - sigma_n), ca.vec(Phi_dot @ sig - dsigma_n),
                   ca.vec(Phi @ joints - joint_n)]
        if nh:
            lifting.append(ca.vec(Phi_dot @ joints[:, :nh] - dhinge_n))
        lifting = ca.vertcat(*lifting)

        H_fixed = None
        if not nh:
            H_fixed = ca.DM(self.spacecraft.inertia(np.zeros(NUM_HINGES)))
        kinematics = []
        for i in range(N):
            s_i = sigma_n[i, :].T
            ss = ca.dot(s_i, s_i)
            B_T = mrp_kinematics_matrix_casadi(s_i).T
            omega_part = 4.0 / (1.0 + ss) ** 2 * (B_T @ dsigma_n[i, :].T)
            if nh:
                H_omega, H_thetaV = momentum_matrices_casadi(self.spacecraft,
                                                             joint_n[i, :nh])
                residual = H_omega @ omega_part + H_thetaV @ dhinge_n[i, :].T
            else:
                residual = H_fixed @ omega_part
            if ng:
                residual = residual + 0.5 * t_f * pyramid_momentum_casadi(
                    joint_n[i, nh:], beta, h_w)
            kinematics.append(residual / MOMENTUM_SCALE)
        kinematics = ca.vertcat(*kinematics)
        boundary = [(Phi[0, :] @ sig).T, (Phi[-1, :] @ sig).T - target]
        if nh:
            hinge_ends = ca.DM(np.vstack([basis.Phi[[0]], basis.Phi_dot[[0, -1]],
                                          basis.Phi_ddot[[0, -1]]]))
            boundary.append(ca.vec(hinge_ends @ joints[:, :nh]))
        if ng:
            gimbal_ends = ca.DM(np.vstack([basis.Phi[[0, -1]], basis.Phi_dot[[0, -1]],
                                           basis.Phi_ddot[[0, -1]]]))
            boundary.append(ca.vec(gimbal_ends @ joints[:, nh:]))
        boundary = ca.vertcat(*boundary)

        # node limits (5.33)-(5.37), linear form; each row: value - bound <= 0
        rate_lim = ca.vertcat(*([hinge_rate] * nh + [gimbal_rate] * ng))
        acc_lim = ca.vertcat(*([hinge_acc] * nh + [gimbal_acc] * ng))
        limits, scales = [], []
        if nh:
            angle = ca.vec(ca.DM(basis.Phi[1:]) @ joints[:, :nh])
            limits += [angle - hinge_angle, -angle - hinge_angle]
            scales += [hinge_angle * ca.DM.ones(2 * angle.numel())]
        rate_value = ca.DM(basis.Phi_dot[1:-1]) @ joints
        acc_value = ca.DM(basis.Phi_ddot[1:-1]) @ joints
        n_in = N - 2
        rate_bound = ca.vec(ca.repmat((0.5 * t_f * rate_lim).T, n_in, 1))
        acc_bound = ca.vec(ca.repmat((0.25 * t_f ** 2 * acc_lim).T, n_in, 1))
        limits += [ca.vec(rate_value) - rate_bound, -ca.vec(rate_value) - rate_bound,
                   ca.vec(acc_value) - acc_bound, -ca.vec(acc_value) - acc_bound]
        scales += [rate_bound, rate_bound, acc_bound, acc_bound]
        if n_extra:
            slot_value = ca.sum2(slot_select * (slot_rows @ joints))
            slot_bound = slot_angle + slot_rate * 0.5 * t_f + slot_acc * 0.25 * t_f ** 2
            limits.append(slot_value - slot_bound)
            scales.append(slot_bound)
        limits = ca.vertcat(*limits)
        n_eq = lifting.numel() + kinematics.numel() + boundary.numel()
        g = ca.vertcat(lifting, kinematics, boundary, limits)
        scale = ca.vertcat(ca.DM.ones(n_eq), ca.fmax(ca.vertcat(*scales), 1e-12))
        self._lbg = np.concatenate([np.zeros(n_eq), np.full(limits.numel(), -np.inf)])
        self._ubg = np.zeros(n_eq + limits.numel())
        self._n_coef, self._n_x, self._n_eq = n_coef, n_x, n_eq
        self._layout = (self.variant, N, S, n_eq, limits.numel())
        opts = dict(DEFAULT_IPOPT_OPTIONS)
        opts.update(solver_options or {})
        start = time.perf_counter()
        nlp = {'x': x, 'p': par, 'f': t_f, 'g': g}
        self._solver = ca.nlpsol(f'cps_vsac_{self.variant}', 'ipopt', nlp, opts)
        self._warm_solver = None
        if n_extra:
            warm = dict(opts)
            warm.update(WARM_START_OPTIONS)
            warm.update(solver_options or {})
            self._warm_solver = ca.nlpsol(f'cps_vsac_{self.variant}_warm', 'ipopt', nlp, warm)
        self._g = ca.Function('g', [x, par], [g, scale])
        self.build_time = time.perf_counter() - start
        half = self.dense_points // 2
        check = np.concatenate([np.linspace(-1.0, 1.0, self.dense_points - half),
                                -np.cos(np.pi * np.arange(half + 1) / half)])
        self._check_t_hat = np.unique(check)
        self._check = chebyshev_matrices(self._check_t_hat, S)

    def __repr__(self):
        return (f'VsacSlewTranscription(variant={self.variant!r}, '
                f'n_nodes={self.basis.n_nodes}, n_terms={self.basis.n_terms}, '
                f'constraint_points={self.constraint_points!r}, '
                f'hinge_angle_margin={self.hinge_angle_margin!r})')

    def hinge_angle_bound(self, problem):
        """
        Return the hinge-angle bound of this NLP, theta_Vmax - margin (Eq. 5.33) [rad].

        Parameters
        ----------
        problem : VsacSlew
            The slew (its theta_Vmax).

        """
        bound = problem.max_hinge_angle - self.hinge_angle_margin
        if bound <= 0.0:
            raise ValueError(f'hinge_angle_margin {self.hinge_angle_margin} rad leaves no '
                             f'hinge range (theta_Vmax = {problem.max_hinge_angle} rad)')
        return bound

    def parameters(self, problem):
        """
        Return the NLP parameters: sigma(t_f), h_W, beta and the five limits.

        Parameters
        ----------
        problem : VsacSlew
            The slew.

        """
        cmg = problem.spacecraft.cmg
        return np.concatenate([problem.target_mrp, [
            cmg.wheel_momentum, cmg.skew_angle, self.hinge_angle_bound(problem),
            problem.max_hinge_rate, problem.max_hinge_acceleration, problem.max_gimbal_rate,
            problem.max_gimbal_acceleration]])

    def _joint_limits(self, problem):
        """Return the (angle, rate, acceleration) limits of each NLP joint column."""
        angle = [self.hinge_angle_bound(problem)] * self.n_hinges + [np.inf] * self.n_gimbals
        rate = ([problem.max_hinge_rate] * self.n_hinges
                + [problem.max_gimbal_rate] * self.n_gimbals)
        acc = ([problem.max_hinge_acceleration] * self.n_hinges
               + [problem.max_gimbal_acceleration] * self.n_gimbals)
        return np.array(angle), np.array(rate), np.array(acc)

    def _extra_parameters(self, entries, problem):
        """
        Return the parameter block of the extra limit rows.

        ``entries`` are (t_hat, joint column, order 0/1/2, sign); unused slots
        hold the inactive row 0 - 1 <= 0.

        """
        S, n, nj = self.basis.n_terms, self.n_extra, self.n_hinges + self.n_gimbals
        rows = np.zeros((n, S))
        select = np.zeros((n, nj))
        angle, rate, acc = np.ones(n), np.zeros(n), np.zeros(n)
        if entries:
            t_hat = np.array([e[0] for e in entries])
            mats = chebyshev_matrices(t_hat, S)
            lim = self._joint_limits(problem)
            for k, (_, joint, order, sign) in enumerate(entries):
                rows[k] = mats[order][k]
                select[k, joint] = sign
                angle[k] = lim[0][joint] if order == 0 else 0.0
                rate[k] = lim[1][joint] if order == 1 else 0.0
                acc[k] = lim[2][joint] if order == 2 else 0.0
        return np.concatenate([rows.ravel(order='F'), select.ravel(order='F'), angle, rate,
                               acc])

    def _excess_points(self, x_opt, problem):
        """Return (worst relative excess, new exchange entries) on the check grid."""
        S = self.basis.n_terms
        nj = self.n_hinges + self.n_gimbals
        t_f = float(x_opt[0])
        coef = x_opt[1 + 3 * S:self._n_coef].reshape(nj, S).T
        lim = self._joint_limits(problem)
        worst, entries = 0.0, []
        for order in (0, 1, 2):
            # the hinge range is a hard stop in the plant: no excess accepted there
            limit = 1.0 + (HINGE_ANGLE_TOLERANCE if order == 0 else self.dense_tolerance)
            values = (self._check[order] @ coef) * (2.0 / t_f) ** order / lim[order]
            for joint in range(nj):
                if not np.isfinite(lim[order][joint]):
                    continue
                worst = max(worst, float(np.max(np.abs(values[:, joint]))))
                for sign in (1.0, -1.0):
                    v = sign * values[:, joint]
                    peak = [k for k in range(v.size) if v[k] > limit
                            and (k == 0 or v[k] >= v[k - 1])
                            and (k == v.size - 1 or v[k] >= v[k + 1])]
                    entries.extend((float(self._check_t_hat[k]), joint, order, sign)
                                   for k in peak)
        return worst, entries

    def _run(self, x0, par, t_f_guess, warm=None):
        """Run IPOPT once; return (x_opt, multipliers, ok, status, iterations)."""
        lbx = np.full(self._n_x, -np.inf)
        lbx[0] = 1e-3 * t_f_guess
        ubx = np.full(self._n_x, np.inf)
        args = {'x0': x0, 'p': par, 'lbx': lbx, 'ubx': ubx, 'lbg': self._lbg, 'ubg': self._ubg}
        solver = self._solver
        if warm is not None:
            solver = self._warm_solver
            args.update(lam_x0=warm[0], lam_g0=warm[1])
        try:
            sol = solver(**args)
            stats = solver.stats()
            return (np.array(sol['x']).ravel(),
                    (np.array(sol['lam_x']).ravel(), np.array(sol['lam_g']).ravel()),
                    bool(stats.get('success', False)),
                    str(stats.get('return_status', 'unknown')), int(stats.get('iter_count', -1)))
        except RuntimeError as error:  # CasADi wraps solver and evaluation errors
            return x0, None, False, f'solver error: {error}', -1

    def _warm_start_from(self, plan):
        """Return (lam_x, lam_g) to warm-start from a plan of the same layout, or None."""
        if plan is None or plan.multipliers is None or self._warm_solver is None:
            return None
        layout, (lam_x, lam_g) = plan.multipliers
        if layout[:4] != self._layout[:4]:
            return None
        n_node_limits = layout[4]
        lam_g = np.concatenate([lam_g[:self._n_eq + n_node_limits], np.zeros(self.n_extra)])
        if lam_g.size != self._lbg.size:
            return None
        return lam_x, lam_g

    def _x0(self, t0, sigma0, hinge0, gimbal0):
        """Return the NLP start vector from coefficients (lifted values consistent)."""
        b = self.basis
        parts = [sigma0]
        if self.n_hinges:
            parts.append(hinge0)
        if self.n_gimbals:
            parts.append(gimbal0)
        joints = np.hstack(parts[1:]) if len(parts) > 1 else np.zeros((b.n_terms, 0))
        x0 = [[t0], sigma0.ravel(order='F'), joints.ravel(order='F'),
              (b.Phi @ sigma0).ravel(order='F'), (b.Phi_dot @ sigma0).ravel(order='F'),
              (b.Phi @ joints).ravel(order='F')]
        if self.n_hinges:
            x0.append((b.Phi_dot @ hinge0).ravel(order='F'))
        return np.concatenate(x0)

    def solve(self, problem, t_f_guess=None, hinge_perturbation=None, gimbal_perturbation=None,
              seed=None, initial_plan=None):
        """
        Minimise t_f for ``problem``, Eq. (5.38), from the thesis start or from a plan.

        Parameters
        ----------
        problem : VsacSlew
            The slew (its spacecraft must have this transcription's geometry).
        t_f_guess : float
            Initial t_f [s]; may be omitted with ``initial_plan``.
        hinge_perturbation, gimbal_perturbation : numpy.ndarray, shape (S, 4), optional
            Added to the thesis start b_l = c_m = 0 [rad].
        seed : int, optional
            Recorded in the report.
        initial_plan : VsacPlan, optional
            Start from this plan (same variant, N and S), e.g. a nodes-only
            optimum refined into a flyable plan.

        Returns
        -------
        VsacPlan
            Check ``plan.success``; a failure carries IPOPT's status text.

        """
        if not isinstance(problem, VsacSlew):
            raise ValueError(f'problem must be a VsacSlew, got {type(problem).__name__}')
        if _spacecraft_key(problem.spacecraft) != _spacecraft_key(self.spacecraft):
            raise ValueError('problem.spacecraft differs from the geometry of this transcription')
        basis = self.basis
        S = basis.n_terms
        if initial_plan is not None:
            if (initial_plan.variant != self.variant
                    or initial_plan.basis.n_nodes != basis.n_nodes
                    or initial_plan.basis.n_terms != S):
                raise ValueError('initial_plan must come from the same variant, N and S')
            t_f_guess = initial_plan.t_f if t_f_guess is None else t_f_guess
            seed = initial_plan.report.seed if seed is None else seed
        if t_f_guess is None or not (np.isfinite(t_f_guess) and t_f_guess > 0.0):
            raise ValueError(f't_f_guess must be > 0 s, got {t_f_guess}')
        if initial_plan is not None:
            start = (float(t_f_guess), initial_plan.sigma_coefficients,
                     initial_plan.hinge_coefficients, initial_plan.gimbal_coefficients)
        else:
            start = initial_guess(problem, basis, t_f_guess, hinge_perturbation,
                                  gimbal_perturbation)
        x0 = self._x0(*start)
        base = self.parameters(problem)
        entries = []
        clock = time.perf_counter()
        iterations, rounds, note = 0, 0, ''
        warm = self._warm_start_from(initial_plan)
        while True:
            par = np.concatenate([base, self._extra_parameters(entries, problem)])
            x_opt, multipliers, ok, status, its = self._run(x0, par, t_f_guess, warm)
            iterations += max(its, 0)
            if warm is not None and not ok:  # warm start failed: retry cold from x0
                x_opt, multipliers, ok, status, its = self._run(x0, par, t_f_guess)
                iterations += max(its, 0)
            if self.constraint_points == 'nodes' or not ok:
                break
            worst, new = self._excess_points(x_opt, problem)
            new = [e for e in new if e not in entries]
            if not new:
                note = (f'; dense check: max |value| / limit - 1 = {worst - 1.0:+.2e} '
                        f'after {rounds} re-solves with {len(entries)} extra rows')
                break
            if rounds >= self.max_rounds or len(entries) + len(new) > self.n_extra:
                ok = False
                note = (f'; dense refinement stopped after {rounds} re-solves with '
                        f'{len(entries)} extra rows: limits exceeded by {worst - 1.0:.2e}')
                break
            entries.extend(new)
            x0, warm, rounds = x_opt, multipliers, rounds + 1
        solve_time = time.perf_counter() - clock
        g_val, scale = (np.array(v).ravel() for v in self._g(x_opt, par))
        violation = _violation(g_val, self._lbg, self._ubg, scale)
        success, text = _verdict(ok, status + note, violation)
        report = SolverReport(success, text, iterations, solve_time, violation,
                              float(t_f_guess), seed)
        nh, ng = self.n_hinges, self.n_gimbals
        sigma_c = x_opt[1:1 + 3 * S].reshape(3, S).T.copy()
        joints = x_opt[1 + 3 * S:self._n_coef].reshape(nh + ng, S).T
        hinge_c = joints[:, :nh].copy() if nh else np.zeros((S, NUM_HINGES))
        gimbal_c = joints[:, nh:].copy() if ng else np.zeros((S, 4))
        stored = None if multipliers is None else (self._layout, multipliers)
        return VsacPlan(float(x_opt[0]), basis, sigma_c, hinge_c, gimbal_c, problem, report,
                        self.constraint_points, self.variant, stored)


def random_joint_perturbations(basis, seed, hinge_scale=0.3, gimbal_scale=1.0):
    """
    Return random rest-to-rest (hinge, gimbal) coefficient perturbations for a multistart.

    Each is :func:`cmg_guidance.minimum_time.random_gimbal_perturbation` (a
    sin^2-windowed sum of three sines with N(0, 1) weights, zero angle, rate and
    acceleration at both ends), the hinges from ``seed`` and the gimbals from
    ``seed + 1000`` so that the two are independent.

    Parameters
    ----------
    basis : ChebyshevBasis
        The transcription basis.
    seed : int
        Seed of ``numpy.random.default_rng``.
    hinge_scale, gimbal_scale : float
        Amplitudes [rad].

    Returns
    -------
    tuple of numpy.ndarray, shape (S, 4)
        (hinge, gimbal) coefficients.

    """
    return (random_gimbal_perturbation(basis, seed, hinge_scale),
            random_gimbal_perturbation(basis, seed + 1000, gimbal_scale))


def multistart_vsac_slew(problem, transcription, t_f_guesses=(10.0, 20.0), seeds=(0, 1, 2),
                         include_thesis_guess=True, hinge_scale=0.3, gimbal_scale=1.0):
    """
    Solve the slew from several starts and keep the fastest successful plan.

    Starts: for every t_f in ``t_f_guesses``, the thesis start (b = c = 0, if
    ``include_thesis_guess``) and one start per seed with
    :func:`random_joint_perturbations`.

    Parameters
    ----------
    problem : VsacSlew
        The slew.
    transcription : VsacSlewTranscription
        A built NLP (its variant and constraint points are used).
    t_f_guesses : sequence of float
        Initial final times [s].
    seeds : sequence of int
        Seeds of the random starts.
    include_thesis_guess : bool
        Also run the unperturbed start for each t_f.
    hinge_scale, gimbal_scale : float
        Amplitudes of the random hinge / gimbal profiles [rad].

    Returns
    -------
    MultistartResult
        ``best`` is the fastest successful plan (the first plan if none succeeded).

    """
    starts = []
    for t_f in t_f_guesses:
        if include_thesis_guess:
            starts.append((t_f, None))
        starts.extend((t_f, seed) for seed in seeds)
    if not starts:
        raise ValueError('multistart needs at least one start')
    plans = []
    for t_f, seed in starts:
        hinge = gimbal = None
        if seed is not None:
            hinge, gimbal = random_joint_perturbations(transcription.basis, seed, hinge_scale,
                                                       gimbal_scale)
        plans.append(transcription.solve(problem, t_f, hinge, gimbal, seed))
    good = [plan for plan in plans if plan.success]
    best = min(good, key=lambda plan: plan.t_f) if good else plans[0]
    return MultistartResult(best, tuple(plans))


def plan_vsac_slew(problem, nodes_transcription, dense_transcription, t_f_guesses=(10.0, 20.0),
                   seeds=(0, 1, 2), include_thesis_guess=True):
    """
    Return a flyable minimum-time plan: multistart on the nodes, then dense refinement.

    Parameters
    ----------
    problem : VsacSlew
        The slew.
    nodes_transcription, dense_transcription : VsacSlewTranscription
        'nodes' and 'dense' NLPs of the same variant, N and S.
    t_f_guesses : sequence of float
        Initial final times of the multistart [s].
    seeds : sequence of int
        Seeds of the random starts.
    include_thesis_guess : bool
        Also run the unperturbed start for each t_f.

    Returns
    -------
    VsacSlewPlanResult
        ``flyable.success`` is False (reason in ``flyable.status``) if the
        multistart or the refinement failed.

    """
    if (nodes_transcription.constraint_points != 'nodes'
            or dense_transcription.constraint_points != 'dense'
            or nodes_transcription.variant != dense_transcription.variant):
        raise ValueError("need a 'nodes' and a 'dense' transcription of the same variant")
    nodes = multistart_vsac_slew(problem, nodes_transcription, t_f_guesses, seeds,
                                 include_thesis_guess)
    if not nodes.success:
        return VsacSlewPlanResult(nodes.best, nodes)
    flyable = dense_transcription.solve(problem, initial_plan=nodes.best)
    return VsacSlewPlanResult(flyable, nodes)
