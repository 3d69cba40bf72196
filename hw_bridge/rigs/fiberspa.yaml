# Seed 004 rig (fiber-reinforced 3-chamber module): three Festo VEAB regulators on a
# 2 bar supply behind an Arduino Uno, resolution 0.00195 bar, NDI Aurora tip sensor.
# The paper operates the chambers up to 0.4 bar (0.05 bar preload included).
# Flash the reference sketch with N_CHANNELS = 3 and MAX_MBAR = 400 for this rig.
name: fiberspa
regulator:
  channels: 3
  min_bar: 0.0
  max_bar: 0.4
