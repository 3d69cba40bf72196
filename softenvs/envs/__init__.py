"""Environment base classes shared by every robot."""
