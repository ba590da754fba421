# Attitude controller (cmg_steering controller). Spacecraft values: cmg_dynamics spacecraft.param.yaml.
/**:
  ros__parameters:
    control_law: quaternion_feedback   # quaternion_feedback (B.53) | modified_quaternion_feedback (B.54) |
                                       #   sliding_mode (B.59)-(B.65)   (registry: cmg_steering/laws.py)
    gain_basis: inertia                # K = k J_s (chapter 4); identity: K = k I (absolute, Sec. 5.2.2)
    slew:                              # feedback-only slews: thesis Sec. 4.4.2 QF + GSR baseline
      k_q: 0.08                        # K_q = 0.08 J_s (printed "K_a")
      k_omega: 0.4                     # K_omega = 0.4 J_s
    cleanup:                           # after an open-loop maneuver: Table 4.4
      k_q: 0.7                         # K_q = 0.7 J_s
      k_omega: 1.0                     # K_omega = 1.0 J_s
    sliding_mode:                      # sigma = d_omega + P1 d_rho (B.59), u_r of (B.63)
      slew:                            # P1 = p1 I [1/s], p = k_p J_s [N m s]; p1 k_p = 0.08 = the QF slew k_q
        p1: 0.2
        k_p: 0.4
      cleanup:                         # p1 k_p = 0.7 = the QF clean-up k_q
        p1: 0.7
        k_p: 1.0
