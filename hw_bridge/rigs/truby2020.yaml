# Seed 003 rig (sensorized trunk-like arm, Truby, Della Santina, Rus 2020, Section III-B):
# a 16-line pressure manifold (regulator bridge firmware RB1 built with N_CHANNELS = 16),
# 12 of its lines inflate the 12 actuators with 0-120 kPa; OptiTrack Motive (100 frames/s)
# tracks rigid bodies at the base {S_0} and at the end of each segment {S_1}..{S_3}; the
# NI USB-6212 DAQ (1000 Hz) reads the 12 strip divider voltages and Motive streams them as a
# NatNet device. Schema: hw_bridge/README.md ("Trunk arm rigs"). Edit ports, IPs and ids.
name: truby2020
env: TrunkArm-v0
manifold:
  port: /dev/ttyACM0
  baudrate: 115200
  timeout_s: 0.2
  retries: 3
  watchdog_s: 1.0
  lines: 16
  chamber_lines: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]   # line of S1 act. 1-4, S2 act. 1-4, S3 act. 1-4
  min_kpa: 0.0
  max_kpa: 120.0          # the paper's inflation range
  max_rate_kpa_s: null
mocap:
  server: 192.168.1.10    # the Motive PC
  command_port: 1510
  data_port: 1511
  multicast_group: 239.255.42.99   # Motive's default multicast stream; null for unicast
  local_ip: 192.168.1.20  # this PC's address on the mocap network
  timeout_s: 0.5
  base: 1                 # rigid body id of {S_0} in Motive (pivot aligned with the arm's base frame)
  frames: [2, 3, 4]       # rigid body ids of {S_1}, {S_2}, {S_3}
  missing_retries: 3
daq:
  device: 1               # NatNet device id of the USB-6212 in Motive
  channels: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]   # ai channel of strips 1..12
settle:
  hold_s: 3.0             # seed 003's sweeps hold each level 3 s
  vent_tolerance_kpa: 2.0
  vent_timeout_s: 5.0
  rest_s: 3.0
emulate:                  # softenvs-hw emulate only
  firmware_max_kpa: 150.0
  tau_s: 0.05
  noise_m: 1.0e-4
  rate_hz: 100.0
  daq_samples: 10         # 1000 Hz DAQ / 100 frames/s
