"""racooper-sumo: RSU-assisted resource allocation for V2I collaborative perception on SUMO."""

__version__ = "0.1.0"
