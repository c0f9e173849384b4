"""The lab layer: tools that drive simulations (rollouts with per-step observables,
material genesis, virtual laboratory tests, calibration).  Imports point down only."""
