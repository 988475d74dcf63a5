"""Python side of the Secure CAEV FMU (the FMI 2.0 Co-Simulation unit built by ``caev pack``)."""

__version__ = "0.1.0"
