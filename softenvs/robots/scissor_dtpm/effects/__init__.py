"""Effects of the scissor DTPM (kind "dtpm"), one module each, registered by EFFECTS.md name.
Imported module by module when the kind's registry is first used (its registration entry's
``effect_package``, softenvs.effects.base): a new effect is a new module here."""

