# Seed 000 rig (two-segment morphable-chamber manipulator): six Hoerbiger Tecno Basic
# regulators (0-1.8 bar) behind an Arduino Uno R4, NDI Aurora tracking.
# Channels 1-3: proximal segment chambers, 4-6: distal (as p1..p6 in shared/data/korn2026).
# The paper's safe operating range is 0-1.6 bar; no rate limit is stated, so none is set.
name: korn2026
regulator:
  channels: 6
  min_bar: 0.0
  max_bar: 1.6
  max_rate_bar_s: null
