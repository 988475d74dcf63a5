"""Python side of the Secure CAEV FMU (the FMI 2.0 Co-Simulation unit built by ``caev pack``).

- :mod:`secure_caev.gym_env`: :class:`SecureCaevEnv`, the Gymnasium environment over the FMU,
  registered as ``"SecureCaev-v0"`` (``gymnasium.make("SecureCaev-v0", fmu="dist/SecureCaev.fmu")``);
- :mod:`secure_caev.model`: the FMU's vocabulary read from its ``modelDescription.xml``
  (parameters, inputs and their declared ranges, scenario blocks, attack channels);
- :mod:`secure_caev.runs`: run the project's scenario files (TOML/JSON, the schema of
  ``caev simulate``) and golden cases (``tests/golden/<case>/``) through any FMU with FMPy;
- :mod:`secure_caev.sweep`: the Case-2 attack-limit bisection by FMPy
  (``python -m secure_caev.sweep --help``).
"""

__version__ = "0.1.0"

ENV_ID = "SecureCaev-v0"


def _register():
    try:
        import gymnasium
    except ImportError:  # the environment needs the `gym` extra; the FMPy helpers do not
        return
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="secure_caev.gym_env:SecureCaevEnv")


_register()
