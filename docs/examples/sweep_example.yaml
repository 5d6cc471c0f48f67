# A sweep spec for `tether-sim sweep --spec docs/examples/sweep_example.yaml --out out/sweep`.
#
# Each condition is run once per seed (seed_base .. seed_base + seeds - 1), from trim, for `duration`
# seconds of von Karman turbulence. Keys of a condition:
#   name       label in the output (default U<wind>_s<sigma>)
#   wind       mean wind, m/s                      (parameter wind.speed)
#   sigma      target vertical gust intensity, m/s (turbulence.sigma; > 0)
#   duration   run length, s                       (turbulence.duration)
#   seed_base  first seed                          (turbulence.seed)
#   seeds      number of seeds (runs)              1 .. 10000; the Gumbel fit needs >= 2, 10-20 is usual
#   section.key  any parameter, as --set takes it  (tether-sim params lists them with their ranges)
# `defaults` apply to every condition that does not set the key itself; anything not set comes from
# --config / --set (default config/kari_32m.yaml). The same spec as CSV: a header row of these keys
# and one row per condition (docs/examples/sweep_example.csv).
defaults:
  duration: 600
  seed_base: 1
  seeds: 20
conditions:
  - {name: U17.5_s0.9, wind: 17.5, sigma: 0.9}
  - {name: U17.5_s2.5, wind: 17.5, sigma: 2.5}
