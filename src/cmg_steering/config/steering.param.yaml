# Steering law (cmg_steering steering). Spacecraft values: cmg_dynamics spacecraft.param.yaml.
/**:
  ros__parameters:
    steering_law: gsr                # SGCMG (cmg.type pyramid | array): gsr (B.66)-(B.77) | sr |
                                     #   moore_penrose (B.78) | wsr (B.85)-(B.86) | iksl (B.87)-(B.120, pyramid only)
                                     # vsdgcmg: vsdgcmg_ik (3.4)-(3.26) | solution_switching (3.1)-(3.36) |
                                     #   tsukahara (B.121)-(B.126)
                                     # vsac: vsac_wsr (5.8)-(5.11)   (registry: cmg_steering/laws.py)
    use_feedforward: true            # lockstep: wait for guidance feedforward each period
    gsr:
      lambda0: 0.001                 # lambda0, Table 4.4
      mu: 10.0                       # mu, Table 4.4
      epsilon0: 0.01                 # epsilon_i amplitude, Table 4.4
      jitter_frequency: 6.283185307179586   # [rad/s] 2 pi, Table 4.4
      jitter_phases: [0.0, 0.3333333333333333, 0.6666666666666666]  # [rad] (i-1)/3 literally, Table 4.4
      normalized: true               # m and lambda from A / h_w (reproduces Fig. 4.11)
    moore_penrose:
      singular_tolerance: 1.0e-6     # relative singular-value cut-off [-]
    wsr:                             # Wie's weighted SR inverse (B.85)-(B.86)
      weights: [1.0, 1.2, 1.4, 1.6]  # W_i > 0, one per gimbal; distinct values (own choice, none in the thesis)
      lambda0: 0.001                 # as gsr (Table 4.4)
      mu: 10.0
      epsilon0: 0.01
      jitter_frequency: 6.283185307179586   # [rad/s]
      jitter_phases: [0.0, 0.3333333333333333, 0.6666666666666666]  # [rad]
      normalized: true
    iksl:                            # Yamada's IKSL + IKCP for the pyramid (B.87)-(B.120); Delta t = step_period
      det_epsilon: 0.001             # epsilon of (B.107) ("a small positive number", own choice)
      max_iterations: 10             # IKCP Newton iterations at most
      tolerance: 1.0e-10             # [rad] IKCP stop on |Delta theta_a|
      fallback_damping: 0.001        # damped least squares when no frozen-gimbal IK solution exists
    solution_switching:              # VSDGCMG IKSL with solution switching, Sec. 3.2; Delta t = step_period
      prediction_horizon: 1.0        # [s] T1, Sec. 3.3
      switching_time: 2.0            # [s] T2, Sec. 3.3
      singular_threshold: 0.1        # epsilon on |cos theta_I|_min, Sec. 3.3
      prediction_step: 0.1           # [s] Euler step of the T1 prediction, Sec. 3.3
    tsukahara:                       # Tsukahara's VSDGCMG law (B.121)-(B.126)
      delta: 0.2                     # singular zone |cos theta_I| < delta, Sec. 3.3
      threshold: 0.2                 # [rad] l of the pass/avoid rule, Sec. 3.3
      decision: free                 # free (rule of Sec. B.3.3) | avoid | pass (forced)
      branch_angle: inner            # inner | folded reading of theta_v (digest ambiguity 12)
    vsac_wsr:                        # VSAC + CMG weighted SR inverse (5.8)-(5.11), Sec. 5.2.2
      weights: [1.0e4, 1.0e4, 1.0e4, 1.0e4, 1.0, 1.0, 1.0, 1.0]   # diag(W): hinges, then gimbals
      lambda0: 1.0e-5                # Table 5.3
      mu: 1.0e5                      # Table 5.3
      epsilon0: 0.01                 # Table 5.3
      jitter_frequency: 6.283185307179586   # [rad/s] 2 pi, Table 5.3
      jitter_phases: [0.0, 0.3333333333333333, 0.6666666666666666]  # [rad] (i-1)/3 literally
      hinge_braking: 0.02            # [rad/s^2] hinges slide into their stops (not in the thesis)
      hinge_rate_damping: 0.1        # [1/s] null-space hinge-rate damping; 0: the literal law
