# Seed 000 rig (two-segment morphable-chamber manipulator): six Hoerbiger Tecno Basic
# regulators (0-1.8 bar) behind an Arduino Uno R4, NDI Aurora tracking.
# Channels 1-3: proximal segment chambers, 4-6: distal (as p1..p6 in shared/data/korn2026).
# The paper's safe operating range is 0-1.6 bar; no rate limit is stated, so none is set.
# Schema: hw_bridge/README.md. Edit the ports for your machine.
name: korn2026
env: SoftPneumatic2Seg-v0
regulator:
  port: /dev/ttyACM0
  baudrate: 115200
  timeout_s: 0.2
  retries: 3
  watchdog_s: 1.0
  channels: 6
  min_bar: 0.0
  max_bar: 1.6
  max_rate_bar_s: null
tracker:
  port: /dev/ttyUSB0
  baudrate: 9600        # the Aurora's power-on rate (hw_bridge.ndi does not send COMM)
  timeout_s: 1.0
  base: 0B              # the sensor that barely moves in the korn2026 logs
  tips:
    proximal_tip: 0C    # ~57 mm from the base sensor
    distal_tip: 0A      # ~25 mm beyond 0C
  missing_retries: 3
settle:
  hold_s: 2.0           # seed 000: 2 s settle before each reading
  rest_s: 5.0
  still_tolerance_mm: 0.05
  still_interval_s: 0.5
  still_timeout_s: 30.0
# record: {path: logs/korn2026_run.csv, sample_period_s: 0.5}   # the real logs' 0.5 s sampling
emulate:                # softenvs-hw emulate only
  firmware_max_bar: 1.8 # the sketch's MAX_MBAR for the Hoerbiger regulators
  tau_s: 0.05
  noise_m: 5.0e-5
  base_position_mm: [-6.0, -49.4, -217.9]
