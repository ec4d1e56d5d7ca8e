"""The project's identification excitation: nominal command, spans, the composite commands.

What Cassie's closed loop is excited with (the paper's protocol, Li et al.
RSS 2022): about the nominal command ``NOMINAL_COMMAND`` one channel at a
time is driven by random steps (40 % of the record), random ramps (40 %)
and a 0 -> 1 Hz linear chirp (20 %) inside ``AMPLITUDE_RANGES``, after
``LEAD_IN`` s at nominal, sampled at ``COMMAND_RATE_HZ``. Identification,
the comparison and the campaign excite with it; training uses it only to
keep (or, with ``excitation_share``, put) windows of it in its commands.
"""

from __future__ import annotations

import numpy as np

from drake_cassie import names
from drake_cassie.sysid.excitation import (ChannelExcitation, CompositeSchedule,
                                           multichannel_composite_excitation)

# Nominal command and the span each channel is excited over (offsets from
# nominal), chosen inside the range the walking expert tracks reliably.
NOMINAL_COMMAND = np.array([0.3, 0.0, 0.92, 0.0])
AMPLITUDE_RANGES = [(-0.3, 0.3), (-0.2, 0.2), (-0.07, 0.06), (-0.4, 0.4)]
LEAD_IN = 5.0  # s at nominal before the excitation starts
COMMAND_RATE_HZ = 100.0  # samples of the excitation fed to the command source


def channel_excitations(nominal=NOMINAL_COMMAND,
                        amplitude_ranges=AMPLITUDE_RANGES) -> list[ChannelExcitation]:
    """One ChannelExcitation per command channel: ``nominal`` (4,) and spans about it."""
    return [ChannelExcitation(name, float(value), tuple(span)) for name, value, span in
            zip(names.COMMAND_CHANNELS, nominal, amplitude_ranges)]


def schedule_for(duration: float) -> CompositeSchedule:
    """The paper's 200/200/100 s composite, scaled to ``duration`` seconds."""
    return CompositeSchedule(step_duration=0.4 * duration, ramp_duration=0.4 * duration,
                             chirp_duration=0.2 * duration)


def excitation_commands(channel: int, duration: float, seed: int, *,
                        nominal=NOMINAL_COMMAND, amplitude_ranges=AMPLITUDE_RANGES):
    """Command times (s) and values (K x 4): lead-in at nominal, then the composite.

    ``nominal`` (4,) [m/s, m/s, m, rad/s] and ``amplitude_ranges`` (4 spans
    about it) default to the project's NOMINAL_COMMAND and AMPLITUDE_RANGES.
    """
    nominal = np.asarray(nominal, dtype=float)
    excitation = multichannel_composite_excitation(
        COMMAND_RATE_HZ, channel_excitations(nominal, amplitude_ranges),
        rng=np.random.default_rng([seed, channel]),
        excited=[names.COMMAND_CHANNELS[channel]], schedule=schedule_for(duration))
    times = np.concatenate([[0.0], LEAD_IN + excitation.timepts])
    values = np.vstack([nominal, excitation.values])
    times = np.append(times, times[-1] + 1.0 / COMMAND_RATE_HZ)
    values = np.vstack([values, values[-1]])
    return times, values, excitation.chirp
