"""The release: what `scanshade --version` prints and what batch keys its up-to-date checks on."""

__version__ = "0.1.0"
