"""The Menagerie-style model folders (robot.xml, scene.xml, README.md, LICENSE), shipped as
package data: ``softenvs models export DIR`` writes them, ``python -m softenvs.robots.<robot>.export``
regenerates them here from the builders."""
