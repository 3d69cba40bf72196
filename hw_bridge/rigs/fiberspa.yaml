# Seed 004 rig (fiber-reinforced 3-chamber module): three Festo VEAB regulators on a
# 2 bar supply behind an Arduino Uno, resolution 0.00195 bar, NDI Aurora tip sensor.
# The paper operates the chambers up to 0.4 bar (0.05 bar preload included).
# Flash the reference sketch with N_CHANNELS = 3 and MAX_MBAR = 400 for this rig.
# softenvs has no simulator of this module yet: the backend's nominal model (for rendering)
# is the one-segment flagship, and logs are tagged SoftPneumatic1Seg-v0.
# Schema: hw_bridge/README.md. Edit the ports for your machine.
name: fiberspa
regulator:
  port: /dev/ttyACM0
  watchdog_s: 1.0
  channels: 3
  min_bar: 0.0
  max_bar: 0.4
tracker:
  port: /dev/ttyUSB0
  base: null            # the paper tracks one tip sensor: poses in the field generator's frame
  tips:
    distal_tip: 0A
settle:
  hold_s: 2.0           # "the tip orientation had to reach steady state" before the next level
  rest_s: 3.0
