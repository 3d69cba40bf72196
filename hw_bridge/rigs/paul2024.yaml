# Seed 001 rig (one PAUL segment): an Arduino Uno opens each bladder's inlet (1.5 bar supply) or
# exhaust valve for a signed time (protocol PV1) and reads the three stretch cords through
# INA3221 amplifiers; a two-camera tracker of the tip beacon (three coloured balls) answers tip
# requests over UDP (protocol CT1). Protocols: hw_bridge/paul.py and PROTOCOL.md.
# Schema: hw_bridge/README.md ("PAUL rigs"). Edit the port and the tracker's address.
name: paul2024
env: PaulSegment-v0
valves:
  port: /dev/ttyACM0
  baudrate: 115200
  timeout_s: 0.2
  retries: 3
  max_inflate_ms: 1000   # the seed: "[0, 1000] ms for safety reasons"
  max_exhaust_ms: 1000
camera:
  host: 127.0.0.1        # the tracking PC
  port: 9870
  timeout_s: 0.2
  retries: 2
  missing_retries: 3     # LOST readings re-read (frame_period_s apart) before SensorMissing
  frame_period_s: 0.0333
  stale_after_s: 0.5
settle:
  rest_s: 1.0            # after the 1000 ms vent
emulate:                 # softenvs-hw emulate only
  firmware_max_ms: 1000
  camera_fps: 30
  seed: 0
  noise: true
