"""Figures published by Li, Zeng, Thirugnanam and Sreenath (RSS 2022), for reports
that put our measurements beside the paper's.

Channels are ``names.OUTPUT_CHANNELS`` order (vx, vy, z, yaw_rate); fit % is
(1 - NRMSE) x 100 on the identification record (2 kHz, 500 s composite per
channel). ``None`` = not reported by the paper. The CNN policy's transfer
functions themselves ship as ``models/identified/paper_cnn_policy.json``
(``sysid.model.paper_cnn_model``).
"""

import dataclasses

from drake_cassie import names


@dataclasses.dataclass(frozen=True)
class PublishedChannel:
    """One channel of one published policy: fit % raw and after the 5 Hz low-pass,
    the cutoff frequency (Hz; None = no clear cutoff), stability and minimum phase."""

    fit_percent: float
    fit_percent_lp5: float | None
    cutoff_hz: float | None
    stable: bool
    minimum_phase: bool


@dataclasses.dataclass(frozen=True)
class PublishedPolicy:
    name: str
    training_samples: float | None
    channels: dict[str, PublishedChannel]


# CNN policy (Sec. IV): all poles and zeros in the left half plane; f_c about
# 0.6 Hz for vx, vy and yaw rate, no clear cutoff in z.
PAPER_CNN_POLICY = PublishedPolicy(
    name="paper CNN policy", training_samples=400e6, channels={
        "vx": PublishedChannel(79.67, None, 0.6, True, True),
        "vy": PublishedChannel(55.87, 83.03, 0.6, True, True),
        "z": PublishedChannel(85.67, None, None, True, True),
        "yaw_rate": PublishedChannel(65.58, 81.77, 0.6, True, True),
    })

# MLP policy: stable, non-minimum phase in vx and vy.
PAPER_MLP_POLICY = PublishedPolicy(
    name="paper MLP policy", training_samples=400e6, channels={
        "vx": PublishedChannel(78.8, None, None, True, False),
        "vy": PublishedChannel(64.22, None, None, True, False),
        "z": PublishedChannel(86.5, None, None, True, True),
        "yaw_rate": PublishedChannel(59.03, None, None, True, True),
    })

PUBLISHED_POLICIES = (PAPER_CNN_POLICY, PAPER_MLP_POLICY)

# Table I (CNN policy): row = fitted channel (chirp on it, the others constant at
# vx = vy = yaw rate = 0, z = 0.98 m), column = an additional chirp while testing;
# diagonal = the fit itself. Before-cutoff (f_c = 0.6 Hz) figures where printed.
PAPER_DECOUPLING_CHANNELS = names.OUTPUT_CHANNELS
PAPER_DECOUPLING_FIT_PERCENT = (
    (82.86, 78.81, 66.17, 57.98),
    (45.65, 80.08, 80.65, 77.76),
    (47.85, 81.12, 83.19, 80.11),
    (53.87, 79.39, 74.5, 83.6),
)
PAPER_DECOUPLING_BEFORE_CUTOFF = (
    (None, None, None, 67.88),
    (69.36, None, None, None),
    (54.29, None, None, None),
    (61.75, None, None, None),
)


def as_dict() -> dict:
    """The published figures as plain data (for ``report.json``)."""
    return {
        "source": "Li, Zeng, Thirugnanam, Sreenath, RSS 2022",
        "policies": [dataclasses.asdict(p) for p in PUBLISHED_POLICIES],
        "decoupling": {"channel_names": list(PAPER_DECOUPLING_CHANNELS),
                       "fit_percent": [list(r) for r in PAPER_DECOUPLING_FIT_PERCENT],
                       "fit_percent_before_cutoff":
                           [list(r) for r in PAPER_DECOUPLING_BEFORE_CUTOFF]},
    }
