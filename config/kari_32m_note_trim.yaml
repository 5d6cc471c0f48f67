# PRESET "note trim": a hull geometry that comes as close to the engineering note's mean tether reactions
# as the note's own premise allows. NOT A PHYSICAL BRIDLE. Partial ros__parameters file: only the keys that
# differ from config/kari_32m.yaml; load_params() lays it over the default file. Use it when a study must be
# compared with the note's published numbers; use the default geometry for physics.
#
# The premise: the note takes its vertical gust scale as that "above 1000 ft", so its aerostat flies above
# 304.8 m. This preset trims there at every Table 3 wind (mass centre at 773 / 595 / 462 / 373 / 312 m at
# 12.5 / 17.5 / 22.5 / 27.5 / 32.5 m/s, pitch 0.32 / 0.71 / 0.89 / 0.98 / 1.04 deg, no tether on the ground),
# and none of its 24 Table 3 runs (seed 1) strikes the ground (lowest mass centre 56 m, at 4.1 m/s / 32.5 m/s).
#
# With the note's coefficients (C_M0 = +0.0216 nose-up at zero lift, axial drag along the hull axis acting at
# the nose) no confluence point below the envelope trims near the 0.5-1 deg the published means imply: the
# drag at the nose, above a low confluence point, pitches the nose up, and the default geometry trims at
# 4-7 deg with tensions +25..+142 % too high. This preset
#   GIVES UP: the confluence point below the envelope - it sits 4.03 m ABOVE the hull axis, on the upper
#             envelope, 7.35 m forward of the CB, so the axial drag acts close to it; the CG 4.89 m below the
#             axis and 3.19 m aft of the CB keeps the hull pitch-stable (calm-air pitch -4.3 deg, nose down).
#   REPRODUCES (tools/calibration.py fit_given_rows with min_altitude_m, docs/hull_derivation.md s. 10): the
#             published means within 5 % at 12.5-22.5 m/s; above them at 27.5 and 32.5 m/s, where it cannot
#             be helped under the premise: at 32.5 m/s the least pitch that flies at 304.8 m (1.0 deg) pulls
#             8.9 kN, +11 % / +14 % above the two published rows (7989 / 7784 N). The note's means there
#             imply a pitch of 0.2-0.5 deg, where the hull flies at 160-220 m (its blown-down state).
#             60-minute Table 3 means against the ten given rows: docs/results.md.
#   WHY THE NOTE MAY HAVE HAD IT: Eq. 18 prints the tether's axial-force lever arm as (r_CT^z - r_CM^x)
#             instead of (r_CT^z - r_CM^z), and the transfer terms of Eq. 23 carry the opposite sign to
#             Eq. 18's; either misprint, if it was in the program, moves the effective confluence point to
#             where this preset puts it, above the axis (docs/hull_derivation.md s. 10).
/**:
  ros__parameters:
    hull:
      cg_aft: 16.97                 # m aft of the nose (3.19 m aft of the CB)
      cg_below: 4.89                # m below the axis (radius 5.45; default 2.0)
      cm_aft: 15.71                 # m: (990 kg at the CG + 650 kg at the CB) / 1640 kg
      cm_below: 2.95                # m
      ct_aft: 6.43                  # m: 7.35 m forward of the CB (default 10.03)
      ct_below: -4.03               # m: NEGATIVE = above the axis, on the upper envelope (default 6.0)
    aero:
      rate_terms: none              # the note's aerodynamic model has no pitch-rate terms (README)
