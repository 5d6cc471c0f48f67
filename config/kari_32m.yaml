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
      slack_tension: 1.0            # N, regularisation of a slack tether (see README)
    sim:
      dt: 0.05                      # s
      theta: 0.52                   # box-scheme time weighting (0.5 = centred)
      newton_tolerance: 1.0e-9
      newton_max_iterations: 10
      max_subdivisions: 8
      position_correction_time: 5.0 # s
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
