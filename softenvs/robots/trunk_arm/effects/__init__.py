"""Effects of the trunk arm (kind "trunk"), one module each, registered by EFFECTS.md name.
Imported module by module when the kind's registry is first used (its registration entry's
``effect_package``, softenvs.effects.base): a new effect is a new module here.

Besides the framework's hooks (softenvs.effects.base), the trunk simulator calls one read-out
hook, on the first effect that defines it (``sim.strip_response``):

``response(e, gauge, dt) -> dR/R0``  relative resistance change (n_strips,) of the strips at
                                     strains e held over the last dt seconds, replacing the
                                     nominal ``gauge * e``; may keep state (play, relaxation).

An effect with no framework hook is read-out only (``Effect.readout_only``): the loop solves the
mechanics without it. One that needs time-stepped physics sets ``Effect.time_stepped``.
"""

