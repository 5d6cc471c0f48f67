# The KARI 32 m aerostat and its tether: the engineering note's Table 1 and Table 2.
# ROS 2 parameter-file format: '/**' matches every node (also in a namespace); the command line
# `tether-sim` reads the same file. Units: SI. Every key is documented in the README's table.
/**:
  ros__parameters:
    tether:
      length: 980.0                 # m, unstretched (Table 1)
      diameter: 0.0158              # m (Table 1)
      mass_per_length: 0.300        # kg/m (Table 1: 300 g/m)
      elastic_modulus: 16.3e9       # Pa (Table 1)
      drag_tangential: 0.035        # C_Dt (Table 1)
      drag_normal: 1.17             # C_Dn (Table 1)
      drag_tangential_reference: perimeter   # skin friction acts on the wetted perimeter pi d
      drag_normal_reference: diameter        # cross-flow drag on the projected width d (the note prints pi d: a misprint)
      nodes: 51
      tension_floor: 100.0          # N, slack regularisation: smallest tension (docs/model.md s. 1.3)
      slack_axial_stiffness_ratio: 0.05   # slack regularisation: axial resistance to shortening when slack
      breaking_load: 60000.0        # N, assumed rating (the note gives none): ~300 MPa on the 15.8 mm section
    sim:
      dt: 0.1                       # s (converged: see README)
      theta: 0.52                   # box-scheme time weighting (0.5 = centred)
      newton_tolerance: 1.0e-6        # scaled update and residual; Newton converges quadratically, so the state is good to ~1e-12
      newton_max_iterations: 10
      max_subdivisions: 8
      position_correction_time: 0.5 # s: the gap is the drift rate times this; the correction velocity equals the drift rate whatever it is
      below_anchor: contact         # contact | fail | warn: the tether lies on the ground (fail/warn: no ground, the note's model)
    ground:                         # used with sim.below_anchor: contact (README, ground contact)
      height: 0.0                   # m relative to the anchor: the anchor sits on the ground
      normal_stiffness: 150.0       # N/m per m of tether: static deflection w/k_g + onset/2 = 19.6 + 5 = 24.6 mm
      onset: 0.01                   # m: stiffness and damping fade in over the first 10 mm (smooth for Newton)
      damping_ratio: 1.0            # of critical, 2 sqrt(k_g m) = 13.4 N s/m^2
      friction_coefficient: 0.5     # synthetic rope on grass/soil
      friction_velocity: 0.05       # m/s: regularisation of Coulomb friction
    environment:
      gravity: 9.80665              # m/s^2
    atmosphere:
      model: isa                    # isa | fixed
      density: 1.225                # kg/m^3, used when model is fixed
      anchor_altitude: 0.0          # m above mean sea level
    wind:
      speed: 20.0                   # m/s, mean horizontal wind (the note's reference case)
      profile: uniform              # uniform | power_law
      profile_exponent: 0.14        # used by power_law only
      profile_reference_height: 500.0   # m above the anchor, used by power_law only
      profile_minimum_height: 1.0   # m, power_law is evaluated at max(z, this): finite at the anchor
      gusts_on_tether: true         # the frozen gust field also acts on the tether nodes
    gust:                           # one-cosine discrete gust: the note's reference case
      speed: 4.11                   # m/s, U_de, positive up
      length: 131.2                 # m, H = 4 hull lengths
      start: 5.0                    # s, onset at the hull
    turbulence:                     # von Karman, Veers' method
      sigma: 0.9                    # m/s
      scale: 762.0                  # m (2500 ft)
      seed: 1
      duration: 3600.0              # s, the note's 60-minute runs
      frequency_min: 0.0            # Hz (0: from the first harmonic 1/duration)
      frequency_max: 1.0            # Hz
      longitudinal: false
      longitudinal_sigma: 0.9       # m/s
      longitudinal_scale: 762.0     # m
    hull:                           # Table 2; positions from the nose (docs/hull_derivation.md)
      weight: 990.0                 # kg, acts at the CG
      buoyancy: 1450.0              # kg, acts at the CB; constant while the density varies
      added_mass_model: single      # single (the note) | separate
      mass: 1640.0                  # kg incl. added mass (Table 2), both axes when single
      mass_axial: 1728.0            # kg, separate only: 990 + gas 500 + k1 rho V (k1 = 0.122, 3:1 spheroid)
      mass_normal: 3058.0           # kg, separate only: 990 + gas 500 + k2 rho V (k2 = 0.804)
      pitch_inertia: 160700.0       # kg m^2 about the mass centre incl. added inertia (Table 2)
      volume: 1746.0                # m^3 (S = V^(2/3) = 145.0 m^2)
      length: 32.8                  # m, reference length C
      diameter: 10.9                # m
      # Positions in m from the nose: *_aft along the axis (aft +), *_below normal to it (down +).
      # The note gives none of them. This is the physically plausible geometry that comes closest to
      # the note's mean tether reactions (a grid over the plausible box, docs/hull_derivation.md s. 10):
      # it still trims at 4-7 deg and overshoots them by +25 % (12.5 m/s) to +142 % (32.5 m/s).
      # config/kari_32m_note_trim.yaml reproduces them, at the price of a non-physical bridle.
      cg_aft: 15.28                 # CG 1.5 m aft of the CB (tail and fins) ...
      cg_below: 2.0                 # ... and 2 m below it (payload, bridle, lower fins)
      cm_aft: 14.69                 # mass centre: (990 kg at the CG + 650 kg gas and added mass at the CB) / 1640
      cm_below: 1.21
      cb_aft: 13.78                 # 0.42 L: centroid of the envelope volume, on the axis
      cb_below: 0.0
      ct_aft: 10.03                 # confluence point 3.75 m forward of the CB (zero-wind pitch -2.9 deg) ...
      ct_below: 6.0                 # ... 0.55 m below the envelope bottom (radius 5.45 m)
    aero:                           # Eqs. 13-15, alpha in degrees
      cn_0: 0.0201
      cn_alpha: -0.0259             # 1/deg
      ca_0: -0.0819
      ca_alpha: 0.0004              # 1/deg
      ca_alpha2: 0.0002             # 1/deg^2
      cm0_0: 0.0216
      cm0_alpha: -0.0116            # 1/deg
      alpha_min: -15.0              # deg, trusted range of the fits (C_A turns positive at -21.3 and +19.3)
      alpha_max: 15.0               # deg
      # Pitch-rate aerodynamics (docs/hull_derivation.md section 4a). The fits above are static: they
      # hold the fins at steady incidence, so only the rate term is added. A pitch rate q moves the fins
      # through the air at q l_f (l_f their arm aft of the mass centre): their incidence changes by
      # q l_f / V, giving Z_q = -rho/2 V K_f l_f and M_q = -rho/2 V K_f l_f^2, K_f = (S_f/2) a_f eta_f.
      rate_terms: fins              # fins | none (the note's model has none; the note-trim preset: none)
      fin_area: 45.52               # m^2, all fins (the note's hull); n >= 3 equally spaced fins act in pitch with half
      # a_f: Helmbold's low-aspect-ratio lift slope in DATCOM's form, a = 2 pi A / (2 + sqrt(4 + A^2 (1 +
      # tan^2 L_c/2) / k^2)), for a pair of opposite fins of aspect ratio A = 2 b^2 / S_panel = 2.0
      # (ASSUMED: the note gives no fin planform; aerostat tail panels are low-aspect, A ~ 1.5-3 per pair),
      # mid-chord sweep L_c/2 = 30 deg (assumed), k = 0.95 (section slope / 2 pi): 2.46/rad; unswept
      # with k = 1: 2.63/rad. Rounded to 2.5.
      fin_lift_slope: 2.5           # 1/rad, on the fins' own area
      # eta_f: no net hull interference (ASSUMED). Slender-body theory would raise the fins' lift in the
      # hull's presence (K_W(B) + K_B(W) > 1 at body radius / semi-span ~ 0.5), the hull's thick aft
      # boundary layer and its downwash lower it; Jones & DeLaurier's fitted fin efficiency was not
      # available here. README: the stability verdict is also given at eta_f = 0.5.
      fin_efficiency: 1.0
      fin_aft: 27.5                 # m, fins' aerodynamic centre at 0.84 L (ASSUMED: fins over 0.72-0.97 L); l_f = 12.8 m
    winch:                          # at the anchor (the drum's exit point); speeds in unstretched m/s, + pays out
      min_length: 300.0             # m: hauling in stops (and brakes) here
      max_length: 1200.0            # m: the drum's capacity (assumed; the note's tether is 980 m)
      max_speed: 1.5                # m/s (90 m/min, an assumed rating: aerostat winches run 30-120 m/min)
      max_acceleration: 0.5         # m/s^2: the drive's limit, also used to stop at a limit or on timeout
      drive: first_order            # ideal | first_order
      time_constant: 0.5            # s, first_order: the drive's speed-loop lag
      command_timeout: 1.0          # s without a valid command: decelerate to rest and brake
