"""Named sets of conditions: the paper's plant and a T3KR-like industrial one.

- "paper": today's conditions (docs/design.md#the-paper-preset): direct drive (N = 1), no friction, ideal drives,
  white encoder noise only, 50/100/150 g objects, saturation off. `t3kr reproduce`'s default.
- "realistic": what a real T3KR would add, each value below with its source or [ours].

The one-effect-at-a-time study (`EFFECTS`) switches on one effect of "realistic" at a time
on top of "paper", so each can be measured alone.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from t3kr.errors import ParameterError
from t3kr.experiments.scenarios import Conditions

REALISTIC_FRICTION = {
    "friction_coulomb": 4.0,
    "friction_viscous": 1.0,
    "friction_stribeck": 1.0,
    "friction_smoothing": 0.01,
    "passive_viscous": 0.01,
    "gear_efficiency": 0.95,
}
"""Friction of the realistic drives, at the joint side [ours]:
Coulomb 4 N·m and viscous 1 N·m·s/rad are ~1% of the 347 N·m joint limit and ~1–5 N·m at the
task's 1–5 rad/s, the order of the no-load running torque of a servo motor with a planetary
gearhead of that size; Stribeck excess 1 N·m (static friction 25% above Coulomb); η = 0.95 is the
catalogue full-load efficiency of a two-stage planetary gearhead (~97% per stage);
0.01 N·m·s/rad at each passive elbow joint (lightly loaded ball or universal joints);
tanh(q̇/0.01 rad/s) for the sign."""

REALISTIC_REDUCER = {"gear_ratio": 12.0, "saturation": True}
"""Reducer [ours, from `studies/gear_ratio.py`]: N = 12 is the smallest ratio that keeps the
9 G scenario's peak motor torque under Table 1's 28.9 N·m (25–26 N·m); the rotor inertia is
reflected as N²·I_act = 0.14 kg·m²; the limit 28.9·N N·m is enforced."""

REALISTIC_ENCODER = {"encoder_bits": 20, "noise_std": 1e-7}
"""Encoders [ours]: 20 bits per motor turn, the class of industrial absolute servo encoders,
i.e. 2π/(2²⁰·12) = 5.0e-7 rad at the joint, plus 1e-7 rad of white jitter (below one count)."""

REALISTIC_DRIVE = {"delay_periods": 1, "current_bandwidth_hz": 1000.0}
"""Drive [ours]: one control period of computation delay (the torque computed from the sample
at t_k is applied from t_k + dt, the usual timing of a sampled controller) and a 1 kHz current
loop (industrial servo drives: 1–3 kHz), i.e. a lag of T = 0.16 ms."""

DISTURBANCE = {"disturbance_force": (50.0, 0.0, 0.0), "disturbance_start": 0.3, "disturbance_duration": 0.2}
"""Disturbance [ours]: 50 N along x on the plate (~0.7 G on its ~7 kg of moving mass, e.g. a
cable snag or a collision with a light object) for 0.2 s from t = 0.3 s, during the first throw
of both scenarios. Not in "realistic" (the paper's D(t) has no stated size); in `EFFECTS`."""

HEAVY_PAYLOADS = {"payload_masses": (0.5, 1.0, 2.0)}
"""Heavy objects [ours]: 0.5, 1 and 2 kg instead of 50/100/150 g (7–28% of the moving mass)."""

PRESETS: dict[str, dict] = {
    "paper": {},
    "realistic": {**REALISTIC_FRICTION, **REALISTIC_REDUCER, **REALISTIC_ENCODER, **REALISTIC_DRIVE},
}
"""Preset name → the Conditions fields it sets (beyond the defaults)."""

EFFECTS: dict[str, dict] = {
    "friction only": REALISTIC_FRICTION,
    "reducer only": REALISTIC_REDUCER,
    "encoder only": {**REALISTIC_ENCODER, "gear_ratio": 1.0},
    "delay only": {"delay_periods": 1},
    "lag only": {"current_bandwidth_hz": 1000.0},
    "disturbance only": DISTURBANCE,
    "heavy payload only": HEAVY_PAYLOADS,
}
"""One effect at a time, each on top of the paper preset."""


def preset_conditions(name: str, **overrides) -> Conditions:
    """The conditions of a preset, with any field overridden.

    Args:
        name: "paper" or "realistic".
        **overrides: Conditions fields that replace the preset's (e.g. control_rate=2000).

    Raises:
        ParameterError: an unknown preset or field.
    """
    if name not in PRESETS:
        raise ParameterError(f"unknown preset {name!r}; valid: {', '.join(PRESETS)}")
    fields = {field.name for field in dataclasses.fields(Conditions)}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise ParameterError(f"unknown condition(s) {', '.join(unknown)}; valid: {', '.join(sorted(fields))}")
    return Conditions(**{**PRESETS[name], **overrides, "preset": overrides.get("preset", name)})


def describe_plant(conditions: Mapping) -> str:
    """One line of the plant effects and discretisation choices, from `Conditions.as_dict()`."""
    c = conditions
    friction = (
        f"joint friction Coulomb {c['friction_coulomb']:g} N·m (tanh(q̇/{c['friction_smoothing']:g} rad/s)), "
        f"viscous {c['friction_viscous']:g} N·m·s/rad, Stribeck +{c['friction_stribeck']:g} N·m, "
        f"gear efficiency {c['gear_efficiency']:g}, passive joints {c['passive_viscous']:g} N·m·s/rad"
        if any(c[k] for k in ("friction_coulomb", "friction_viscous", "friction_stribeck", "passive_viscous"))
        or c["gear_efficiency"] != 1
        else "no friction"
    )
    encoder = (
        f"encoders {c['encoder_bits']} bits/motor turn ({c['encoder_quantum_rad']:.2g} rad at the joint)"
        if c.get("encoder_bits")
        else "no encoder quantisation"
    )
    drive = f"drive delay {c['delay_periods']} period(s), " + (
        f"current loop {c['current_bandwidth_hz']:g} Hz" if c.get("current_bandwidth_hz") else "no current-loop lag"
    )
    disturbance = (
        f"disturbance {tuple(c['disturbance_force'])} N on the plate from {c['disturbance_start']:g} s "
        f"for {c['disturbance_duration']:g} s"
        if any(c["disturbance_force"])
        else "no disturbance"
    )
    masses = c.get("payload_masses")
    payload = "objects " + (", ".join(f"{m:g}" for m in masses) + " kg" if masses else "50, 100, 150 g")
    term = {"previous": "previous (αU(k−1), eq. 2 as written)", "held": "held (exact under ZOH)"}
    feedforward = "mid-period" if c["feedforward_offset"] == 0.5 else f"at t_k + {c['feedforward_offset']:g}·dt"
    return (
        f"Preset {c.get('preset', 'custom')}: {friction}; {encoder}; {drive}; {disturbance}; {payload}. "
        f"IRC's estimator: input term {term[c['estimator_input_term']]}, subtracting the "
        f"{'applied' if c['estimator_input'] == 'applied' else 'commanded'} torque; "
        f"feedforward evaluated {feedforward if c['feedforward_offset'] else 'at t_k (held over the period)'}."
    )
