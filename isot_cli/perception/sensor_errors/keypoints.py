r"""A 2-D keypoint detector's errors (PoseFix, Moon et al. 2019), in the classes of Ronchi & Perona 2017.

A keypoint's error is measured by its keypoint similarity :math:`ks = \exp(-d^2 / (2 s^2 k_i^2))`, :math:`d` the
pixel distance to the truth, :math:`s` the person's scale (the square root of the person's area, estimated from
the keypoints' bounding box [px]) and :math:`k_i = 2\sigma_i` from the keypoint's COCO :math:`\sigma_i`. Each
frame, each keypoint is

* *good* (:math:`ks \ge 0.85`), *jitter* (:math:`0.5 \le ks < 0.85`) or *miss* (:math:`ks < 0.5`): displaced in a
  uniform direction by the :math:`d` of a :math:`ks` drawn uniformly in its class's band (a miss's band is
  :math:`[0.05, 0.5)`);
* *inversion*: reported at its left/right counterpart, plus a good error (the neck and nose have none: their share
  goes to good);

with the declared rates, good taking the rest. With probability ``persistence`` a keypoint keeps last frame's
class and displacement (relative to :math:`s k_i`), so that an error lasts :math:`1 / (1 - p)` frames on average,
as a tracker's errors do; the class rates stay the declared ones. ``scale`` multiplies the three error rates.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from isot_cli import constants as C
from isot_cli.config.sensing import KeypointErrors

#: COCO keypoint sigmas (Lin et al. 2014, cocoapi) in COCO-18 order; the neck, absent from COCO, takes the shoulders'.
_SIGMA = {
    "nose": 0.026,
    "neck": 0.079,
    "shoulder": 0.079,
    "elbow": 0.072,
    "wrist": 0.062,
    "hip": 0.107,
    "knee": 0.087,
    "ankle": 0.089,
    "eye": 0.025,
    "ear": 0.035,
}
COCO_SIGMA = np.array([_SIGMA[name.split("_")[-1]] for name in C.COCO18_KEYPOINTS])
#: Each keypoint's left/right counterpart (itself for the nose and neck).
FLIP = np.array(
    [
        C.COCO18_KEYPOINTS.index(
            name.replace("r_", "x_").replace("l_", "r_").replace("x_", "l_") if name[:2] in ("r_", "l_") else name
        )
        for name in C.COCO18_KEYPOINTS
    ]
)
CLASSES = ("good", "jitter", "miss", "inversion")
GOOD, JITTER, MISS, INVERSION = range(4)
#: The ks bands of the displaced classes: (lowest, highest).
BANDS = {GOOD: (0.85, 1.0), JITTER: (0.5, 0.85), MISS: (0.05, 0.5)}


def distance(ks: np.ndarray) -> np.ndarray:
    """The distance :math:`d / (s k_i)` of a keypoint similarity."""
    return np.sqrt(-2.0 * np.log(ks))


#: COCO's scale is the square root of the person's segment area; a standing person's segment covers about half of
#: the bounding box of its keypoints (an assumption: docs/sensing.md).
SEGMENT_SHARE = 0.5


def person_scale(pixels: np.ndarray) -> float:
    """:math:`s`: the square root of the person's area [px], :data:`SEGMENT_SHARE` of the bounding box of the
    keypoints (N, 2) [px]."""
    finite = pixels[np.all(np.isfinite(pixels), axis=1)]
    if len(finite) < 2:
        return 0.0
    extent = finite.max(axis=0) - finite.min(axis=0)
    return float(math.sqrt(max(SEGMENT_SHARE * extent[0] * extent[1], 0.0)))


class KeypointReading(NamedTuple):
    """One frame of the detector."""

    pixels: np.ndarray  #: (18, 2) reported pixels [px]
    classes: np.ndarray  #: (18,) int: the error class drawn (:data:`CLASSES`)
    scale: float  #: s [px]


class KeypointErrorModel:
    """The detector's errors, frame by frame, with the state that makes them persist."""

    def __init__(self, spec: KeypointErrors, rng: np.random.Generator):
        self.spec, self.rng = spec, rng
        rates = np.array([spec.jitter, spec.miss, spec.inversion]) * spec.scale
        rates = rates / max(1.0, rates.sum())
        self.rates = np.concatenate([[1.0 - rates.sum()], rates])  # good, jitter, miss, inversion
        n = len(C.COCO18_KEYPOINTS)
        self.classes = np.full(n, -1)
        self.offsets = np.zeros((n, 2))  # displacement / (s k_i)

    def _draw(self, which: np.ndarray) -> None:
        n = int(which.sum())
        if n == 0:
            return
        classes = self.rng.choice(len(CLASSES), size=n, p=self.rates)
        unpaired = FLIP[which] == np.flatnonzero(which)
        classes[unpaired & (classes == INVERSION)] = GOOD
        band = np.array([BANDS[GOOD if c == INVERSION else c] for c in classes])
        ks = self.rng.uniform(band[:, 0], band[:, 1])
        angle = self.rng.uniform(0.0, 2.0 * math.pi, n)
        self.classes[which] = classes
        self.offsets[which] = distance(ks)[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])

    def read(self, truth: np.ndarray) -> KeypointReading:
        """The reported pixels of the true ones (18, 2) [px]."""
        if self.spec.scale == 0:
            return KeypointReading(truth.copy(), np.zeros(len(truth), int), person_scale(truth))
        redraw = (self.classes < 0) | (self.rng.uniform(size=len(truth)) >= self.spec.persistence)
        self._draw(redraw)
        s = person_scale(truth)
        base = np.where((self.classes == INVERSION)[:, None], truth[FLIP], truth)
        pixels = base + self.offsets * (s * 2.0 * COCO_SIGMA)[:, None]
        return KeypointReading(pixels, self.classes.copy(), s)


def classify(measured: np.ndarray, truth: np.ndarray, scale: float | np.ndarray) -> np.ndarray:
    """Ronchi & Perona's class of each reported keypoint (N, 18, 2) against the truth (N, 18, 2) with the person
    scales (N,): good, jitter, or, below ks 0.5, inversion when within ks 0.5 of its counterpart, else miss."""
    measured, truth = np.asarray(measured, float).reshape(-1, *np.shape(truth)[-2:]), np.asarray(truth, float)
    truth = truth.reshape(measured.shape)
    kappa = (np.asarray(scale, dtype=float).reshape(-1, 1) * 2.0 * COCO_SIGMA[None, :]) ** 2
    ks = np.exp(-np.sum((measured - truth) ** 2, axis=-1) / (2.0 * kappa))
    ks_flip = np.exp(-np.sum((measured - truth[:, FLIP]) ** 2, axis=-1) / (2.0 * kappa))
    paired = FLIP != np.arange(len(FLIP))
    out = np.full(ks.shape, MISS)
    out[(ks < 0.5) & (ks_flip >= 0.5) & paired[None, :]] = INVERSION
    out[ks >= 0.5] = JITTER
    out[ks >= 0.85] = GOOD
    return out
