"""Physical constants (SI) used across the project: one home for each."""

GRAVITY_M_S2 = 9.81  # standard gravity; the world's g is (0, 0, −GRAVITY_M_S2) in ENU
WATER_DENSITY_KG_M3 = 1000.0
