"""Package layout: ``agents/`` and ``hw_bridge/`` stay top-level folders of the repository but
install as ``softenvs.agents`` and ``softenvs.hw``; ``models_xml/`` ships as
``softenvs.models_xml`` (package data). Everything else is in pyproject.toml."""

from setuptools import find_namespace_packages, find_packages, setup

MAPPED = {"softenvs.agents": "agents", "softenvs.hw": "hw_bridge"}

packages = find_packages(include=["softenvs", "softenvs.*"])
for name, folder in MAPPED.items():
    packages += [name] + [f"{name}.{p}" for p in find_packages(where=folder)]
# the model folders hold only data; listing them keeps their files in the wheel
packages += ["softenvs.models_xml"] + [f"softenvs.models_xml.{p}" for p in
                                       find_namespace_packages(where="models_xml")
                                       if "__pycache__" not in p]

setup(packages=packages,
      package_dir={**MAPPED, "softenvs.models_xml": "models_xml"})
