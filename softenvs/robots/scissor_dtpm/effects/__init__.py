"""Effects of the scissor DTPM (kind "dtpm"), one module each, registered by EFFECTS.md name.
Imported module by module when the kind's registry is first used (its registration entry's
``effect_package``, softenvs.effects.base): a new effect is a new module here.

Besides the framework's hooks (softenvs.effects.base: ``on_command`` acts on the servo target
angles, rad, in signal-path order; ``edit_model`` on the MJCF options), the DTPM simulator
(``sim.ScissorSim``) calls two read-out / mechanism protocols, found by method, not by name:

``encoder(theta) -> reading``  encoder reading (rad) of shaft angles theta (rad), replacing the
                               exact angle; applied by every effect that defines it, in order.
``candidate(target) -> delta``, ``slip(delta, hold) -> delta``, ``commit(target, delta)``
                               play between horn and link (rad per driven link): the static
                               solve holds the play joints at ``candidate``, lets ``slip``
                               release those whose load beats friction (up to 3 passes) and
                               ``commit``s the result; the first effect defining all three.
"""
