"""Python side of the Secure CAEV FMU (the FMI 2.0 Co-Simulation unit built by ``caev pack``),
with the FMU for this platform, the scenario files and the golden cases in the package.

- :func:`paths` (:mod:`secure_caev.files`): where the package's FMU, scenario files and golden
  cases are (``paths().fmu``, ``paths().scenarios["case1-baseline"]``, ``paths().golden[…]``);
- :mod:`secure_caev.gym_env`: :class:`SecureCaevEnv`, the Gymnasium environment over the FMU,
  registered as ``"SecureCaev-v0"`` (``gymnasium.make("SecureCaev-v0")``; the ``gym`` extra);
- :mod:`secure_caev.vector_env`: :func:`make_vec`, the batched environment: N plants stepped in
  Rust (the native extension ``secure_caev._native``) as a Gymnasium ``VectorEnv``, the same
  numbers as ``SecureCaev-v0`` (``gymnasium.make_vec("SecureCaev-v0", num_envs=N)`` too);
  :mod:`secure_caev.sb3`: it as a Stable-Baselines3 ``VecEnv``; :mod:`secure_caev.episodes`:
  the episodes of both environments (the trainer's distribution);
- :mod:`secure_caev.runs`: run scenario files (TOML/JSON, the schema of ``caev simulate``) and
  golden cases through any FMU with FMPy;
- :mod:`secure_caev.model`: the FMU's vocabulary read from its ``modelDescription.xml``
  (parameters, inputs and their declared ranges, scenario blocks, attack channels);
- :mod:`secure_caev.fmu`: one FMU instance whose log messages go to Python's ``logging``;
- :mod:`secure_caev.sweep`: the Case-2 attack-limit bisection by FMPy
  (``python -m secure_caev.sweep --help``);
- :mod:`secure_caev.campaign`, :mod:`secure_caev.ray_driver`: attack campaigns with the ``caev``
  binary, on Ray (the ``campaign`` extra).
"""

from secure_caev.files import paths

__version__ = "0.1.0"
__all__ = ["ENV_ID", "make_vec", "paths"]

ENV_ID = "SecureCaev-v0"


def _register():
    try:
        import gymnasium
    except ImportError:  # the environment needs the `gym` extra; the FMPy helpers do not
        return
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="secure_caev.gym_env:SecureCaevEnv",
                           vector_entry_point="secure_caev.vector_env:SecureCaevVecEnv")


def make_vec(num_envs, **kw):
    """``num_envs`` SecureCaev-v0 environments stepped natively, as a Gymnasium ``VectorEnv``
    (:class:`secure_caev.vector_env.SecureCaevVecEnv`; the ``gym`` extra)."""
    from secure_caev.vector_env import SecureCaevVecEnv

    return SecureCaevVecEnv(num_envs, **kw)


_register()
