"""Hardware-bridge tests: real drivers against pty emulators (a package so that its conftest has its own name)."""
