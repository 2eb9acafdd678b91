"""adeptsim: vibration-aware trajectory design for an elastic planar five-bar robot."""

__version__ = "0.1.0"
