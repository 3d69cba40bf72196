# Seed 002 rig (2-DOF deployable scissor manipulator, DTPM): an STM32 drives the two DHPS 380
# servos by PWM and reads their 12-bit magnetic encoders (4096 counts per turn) and the AR-DN332
# gravity sensor (0-350 g), over USB serial, protocol DT1 (hw_bridge/PROTOCOL.md).
# The seed commands pwm in [1100, 1700] us (eq. (8): theta = (1750 - pwm)/10 deg).
# Schema: hw_bridge/README.md ("DTPM rigs"). Edit the port and the encoder zero for your machine.
name: dtpm2024
env: ScissorDTPM-v0
controller:
  port: /dev/ttyUSB0
  baudrate: 115200
  timeout_s: 0.2
  retries: 3
  min_us: 1100           # the bridge clips every command into [min_us, max_us]
  max_us: 1700
encoders:
  counts_per_rev: 4096   # 12-bit magnetic encoder
  zero_counts: [0, 0]    # count at theta = 0 (link along -X / +X), per servo
  sign: [1, 1]           # +1: counts grow with theta
settle:
  home_us: 1400          # theta_ref = 35 deg, the simulator's home pose
  rest_s: 1.0
emulate:                 # softenvs-hw emulate only
  effects: {payload: {mass_kg: 0.15}}
  firmware_min_us: 1100  # compiled-in servo limits of the STM32 firmware (firmware/dtpm_controller)
  firmware_max_us: 1700
  load_noise_kg: 5.0e-4
  seed: 0
