"""PAUL's effects (robot kind "paul"), one module each, registered under shared/EFFECTS.md names;
imported module by module when the kind's registry is first used (its registration entry's
``effect_package``, softenvs.effects.base): a new effect is a new module here.

Besides the framework's ``edit_model`` hook (softenvs.effects.base), the PAUL simulator calls two
sensor-side hooks when an effect defines them:

``sensor_strain(strain, p_bar) -> strain``  strain (3,) of the three cords (1) given the bladder
                                            gauge pressures (bar); crosstalk adds the swelling.
``sensor_response(strain) -> x``            fractional resistance drop x = 1 - R / R_free (3,)
                                            replacing the nominal linear ``gauge * strain``;
                                            may keep state (hysteresis), updated on every read.
"""


SENSOR_HOOKS = ("sensor_strain", "sensor_response")
