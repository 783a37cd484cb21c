"""hid's version, in a module of its own at the bottom of the house.

Every module that records the version (file headers, provenance, the report's facts)
imports it from here rather than from the package ``hid``, whose ``__init__`` names
every layer: so no import climbs through the container (pyproject.toml
``[tool.importlinter]``).
"""

__version__ = "0.1.0"
