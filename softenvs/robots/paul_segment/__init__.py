"""PAUL (seed 001): one 3-bladder pneumatic silicone segment driven by valve times, with
conductive-rubber stretch sensors and camera tip tracking (env id ``PaulSegment-v0``)."""
