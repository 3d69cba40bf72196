# Seed 003 rig as truby2020.yaml, but the 12 strip voltages are read by this host through NI-DAQmx
# (daq.kind nidaqmx) instead of through Motive's NatNet stream. Needs NI-DAQmx and `pip install nidaqmx`;
# cannot be emulated (softenvs-hw emulate serves the DAQ as a NatNet device only).
name: truby2020-nidaqmx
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
daq:                      # read by this host through NI-DAQmx (hw_bridge/daq.py; untested against a device)
  kind: nidaqmx
  device: Dev1            # the USB-6212's name in NI MAX
  channels: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]   # ai channel of strips 1..12
  terminal: RSE           # single-ended, referenced to AI GND (the strips' dividers share the ground)
  range_v: 10.0           # +-10 V input range
  rate_hz: 1000.0         # the paper's DAQ rate
  samples: 10             # averaged per reading (10 ms, one 100 fps mocap frame)
  timeout_s: 1.0
  gain: 1.0               # V_strip = gain * V_daq + offset_v (a divider or amplifier in between)
  offset_v: 0.0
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
