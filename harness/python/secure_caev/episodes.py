"""The episodes of the Python environments (``SecureCaev-v0`` over the FMU and the batched
native one), drawn by the trainer's own code (``caev_train::episodes::draw_episode``, through the
package's native extension ``secure_caev._native``): one seed gives the same episodes in both
environments, and the distribution is the trainer's ``[env]`` table.

``episodes`` (a dict, both environments' keyword) takes the episode fields of the trainer's
``[env]`` table: ``leaders`` (``us06``, ``udds``, ``hwfet``, and here also ``constant``),
``time_offset_max``, ``p_nominal``, ``p_single_channel``, ``delta_a_max``, ``delta_i_max``,
``p_onset_zero``, ``onset_max``, ``p_ramp``, ``p_sine``, ``p_pulse``, ``p_attack_end`` and the
learning-only ``shaping_*`` terms (unused here: the environments return the paper's reward);
the episode length is ``max_episode_steps`` and the sample time ``defender.sample_time``.
The leader defaults to the ``leader.profile`` start value (else US06), and an episode's start
in its cycle adds to the ``leader.time_offset`` start value.

``reset(options=…)`` forces an episode: ``{"delta_a": …, "delta_i": …, "onset": …}`` steps
(missing ones 0) on the drawn leader, or ``{"episode": {...}}`` a whole episode in the trainer's
format, e.g. ``{"leader": "udds", "time_offset": 0, "attack": {"delta_a": [{"kind": "sine",
"amplitude": 3, "frequency": 0.2}], "delta_i": []}}`` (profiles as in scenario files).
"""

import json

from secure_caev import _native

OPTIONS = tuple(_native.OPTIONS)
# Start values the episode decides (the leader and its start), and the environment itself.
LEADER, OFFSET = "leader.profile", "leader.time_offset"


def leader_names(codes):
    """The leader code names of the FMU (index = code)."""
    return list(codes.get(LEADER, []))


def episode_config(episodes, start_values, codes):
    """(JSON text of the episode distribution, the start values without the leader profile,
    the base time offset) from the ``episodes`` dict and the checked start values."""
    cfg = dict(episodes or {})
    values = dict(start_values)
    if LEADER in values:
        name = leader_names(codes)[int(values.pop(LEADER))]
        if "leaders" in cfg and list(cfg["leaders"]) != [name]:
            raise ValueError(f"start_values {LEADER} = {name!r} and episodes.leaders = {cfg['leaders']!r} "
                             "disagree; give the leaders in episodes alone")
        cfg["leaders"] = [name]
    base_offset = float(values.get(OFFSET, 0.0))
    return json.dumps(cfg), values, base_offset


def forced_options(options):
    """The JSON text of reset's options (none: draw)."""
    if not options:
        return None
    if not isinstance(options, dict):
        raise ValueError(f"reset(options=...): must be a dict with keys from {', '.join(OPTIONS)}")
    return json.dumps(options)
