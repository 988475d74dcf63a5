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

The keywords ``SecureCaev-v0`` took before its episodes were the trainer's (``delta_a_range``,
``delta_i_range``, ``onset_range``, ``p_nominal``) still work, with a ``DeprecationWarning``:
:func:`legacy_episodes` says what each sets.
"""

import json
import math
import warnings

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


def check_attack_ranges(distribution, vocab):
    """The episodes' attack values within the FMU's declared ranges of its attack inputs: a
    channel's drawn profile (step, ramp, sine or pulse of magnitude m) stays within ±m, m up
    to ``delta_a_max`` or ``delta_i_max`` of ``distribution`` (the JSON of the fields in use,
    the native stream's ``distribution``)."""
    c = json.loads(distribution)
    for field, name in (("delta_a_max", "attack.delta_a"), ("delta_i_max", "attack.delta_i")):
        m, var = float(c[field]), vocab.inputs[name]
        if not (var.in_range(-m) and var.in_range(m)):
            raise ValueError(f"episodes.{field} = {m:g}: the attack range [{-m:g}, {m:g}] of {name} is outside "
                             f"the FMU's declared range {var.range_text()}")


# The earlier keywords of SecureCaev-v0 (and of the batched environment, for the same vocabulary).
LEGACY = ("delta_a_range", "delta_i_range", "onset_range", "p_nominal")


def _range(name, value):
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: must be a pair (low, high) of numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"{name} = ({lo:g}, {hi:g}): must be finite with low <= high")
    return lo, hi


def legacy_episodes(episodes, delta_a_range=None, delta_i_range=None, onset_range=None, p_nominal=None):
    """``episodes`` (a dict or None) with the earlier keywords translated into its fields:
    ``delta_a_range=(-m, m)`` is ``delta_a_max = m`` (the draw U(-m, m) is |Δa| ~ U(0, m) with a
    random sign, the trainer's), ``delta_i_range=(-m, m)`` is ``delta_i_max = m``,
    ``onset_range=(0, m)`` is ``onset_max = m`` with ``p_onset_zero = 0`` (onsets on the agent
    grid in (0, m]; m = 0: every onset 0), ``p_nominal`` is itself. A range the trainer's
    distribution cannot draw, or a field given both here and in ``episodes``, is refused."""
    cfg = dict(episodes or {})
    fields = {}
    for name, value, field in (("delta_a_range", delta_a_range, "delta_a_max"),
                               ("delta_i_range", delta_i_range, "delta_i_max")):
        if value is not None:
            lo, hi = _range(name, value)
            if lo != -hi:
                raise ValueError(f"{name} = ({lo:g}, {hi:g}): the episodes draw a magnitude ~ U(0, m) with a "
                                 f"random sign, the range (-m, m); give a symmetric range or episodes="
                                 f"{{'{field}': m}}")
            fields[field] = hi
    if onset_range is not None:
        lo, hi = _range("onset_range", onset_range)
        if lo != 0.0:
            raise ValueError(f"onset_range = ({lo:g}, {hi:g}): the episodes draw onsets in (0, onset_max] "
                             "(or 0); give a range (0, m) or episodes={'onset_max': m, 'p_onset_zero': p}")
        fields.update(onset_max=hi, p_onset_zero=1.0 if hi == 0.0 else 0.0)
    if p_nominal is not None:
        fields["p_nominal"] = p_nominal
    both = [k for k in fields if k in cfg]
    if both:
        raise ValueError(f"episodes.{both[0]} is also set by an earlier keyword ({', '.join(LEGACY)}); "
                         "give it in episodes alone")
    if fields:
        given = [k for k, v in zip(LEGACY, (delta_a_range, delta_i_range, onset_range, p_nominal)) if v is not None]
        warnings.warn(f"{', '.join(given)}: the earlier spelling of episodes={fields!r}; give that instead",
                      DeprecationWarning, stacklevel=3)
    cfg.update(fields)
    return cfg


def forced_options(options):
    """The JSON text of reset's options (none: draw)."""
    if not options:
        return None
    if not isinstance(options, dict):
        raise ValueError(f"reset(options=...): must be a dict with keys from {', '.join(OPTIONS)}")
    return json.dumps(options)
