"""Display names of tracks and estimates: the number of the true object each one follows.

The terminal's summary numbers the true vortices and obstacles ("obstacle 2"); the viewer
uses the same numbers, so a person can match what they read with what they see. The
recording is made by the simulator, which knows the truth; the tracker does not, and
nothing here reaches it: the names are labels on the drawing only.
"""

from __future__ import annotations

import numpy as np

#: chi-square 99 % quantile with 2 degrees of freedom: a track within this squared
#: Mahalanobis distance of a true object is taken to follow it (display names only).
NAME_GATE = 9.2103


def squared_mahalanobis(means: np.ndarray, covs: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(M, 2) means with (M, 2, 2) covariances against (K, 2) points -> (M, K) d²."""
    d = points[None, :, :] - means[:, None, :]  # (M, K, 2)
    # Symmetrised, and a nanometre of jitter so a singular covariance still solves.
    cov = 0.5 * (covs + np.swapaxes(covs, -1, -2)) + 1e-9 * np.eye(2)
    sol = np.linalg.solve(cov[:, None, :, :], d[..., None])[..., 0]
    return np.einsum("mki,mki->mk", d, sol)


def vortex_estimate_names(means: np.ndarray, covs: np.ndarray, truth_xy: np.ndarray) -> list[str]:
    """ "vortex <k> est." for an estimate with true vortex ``k`` inside its 99 % gate (the
    nearest one), else "vortex estimate". Decided afresh at every row: the recorder is
    given no vortex track ids to remember a name by, unlike :class:`TruthNames`."""
    names = ["vortex estimate"] * len(means)
    if len(means) and len(truth_xy):
        d2 = squared_mahalanobis(means, covs, truth_xy)
        names = [
            f"vortex {int(np.argmin(r))} est." if r.min() <= NAME_GATE else "vortex estimate"
            for r in d2
        ]
    return names


class TruthNames:
    """Display names of tracks: the number of the true object a track follows, as the
    terminal prints it ("obstacle 2"), or "track <id>" while it follows none.

    A track gets the number of the nearest true object (squared Mahalanobis distance
    under its covariance) once that distance is within the 99 % gate, and keeps it for
    the rest of the run, so a name never jumps between objects.
    """

    def __init__(self, noun: str) -> None:
        self.noun = noun
        self._truth_of: dict[int, int] = {}

    def names(self, track_ids, means, covs, truth_xy) -> list[str]:
        ids = [int(i) for i in np.asarray(track_ids).reshape(-1)]
        m = np.asarray(means, float).reshape(-1, 2)
        truth = np.asarray(truth_xy, float).reshape(-1, 2)
        new = [k for k, i in enumerate(ids) if i not in self._truth_of]
        if new and truth.shape[0]:
            c = np.asarray(covs, float).reshape(-1, 2, 2)
            d2 = squared_mahalanobis(m[new], c[new], truth)
            for row, k in enumerate(new):
                best = int(np.argmin(d2[row]))
                if d2[row, best] <= NAME_GATE:
                    self._truth_of[ids[k]] = best
        return [
            f"{self.noun} {self._truth_of[i]}" if i in self._truth_of else f"track {i}" for i in ids
        ]
