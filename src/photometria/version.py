"""The package version (a leaf, so that the command and the sweeps name it without importing the package)."""

__version__ = "0.1.0"
