"""Which RSU serves each vehicle of a city: the strongest median large-scale gain, with
hysteresis, and the handovers it makes.

The median large-scale gain toward RSU r is ``-PL(d_r)`` (TR 36.885 V2I path loss,
`phy.pathloss.v2i_pathloss_db`; the antenna gains and noise figures are the same at every
RSU, so they do not change the order). Shadowing is left out of the choice on purpose: a
vehicle would otherwise hand over on every shadowing fluctuation, and real handover rules
filter the measured RSRP over hundreds of ms for the same reason. A vehicle seen for the first
time joins its strongest RSU; afterwards it hands over only when another RSU beats its serving
one by ``margin_db`` (ties: the lowest RSU index).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from racooper_sumo.phy.pathloss import v2i_pathloss_db


class Association:
    """The serving RSU of every vehicle, updated once per period in time order.

    Args:
        rsu_xy_m: RSU positions [m], shape [R, 2].
        margin_db: hysteresis [dB], >= 0 (`TrafficConfig.handover_margin_db`).
        rsu_height_m, vehicle_height_m: antenna heights of the path loss [m].
    """

    def __init__(
        self,
        rsu_xy_m: ArrayLike,
        margin_db: float,
        rsu_height_m: float = 25.0,
        vehicle_height_m: float = 1.5,
    ) -> None:
        self.rsu_xy_m = np.asarray(rsu_xy_m, dtype=np.float64).reshape(-1, 2)
        if not margin_db >= 0:
            raise ValueError(
                f"margin_db={margin_db!r} must be >= 0 [dB]; set traffic.handover_margin_db"
            )
        self.margin_db = float(margin_db)
        self.rsu_height_m = float(rsu_height_m)
        self.vehicle_height_m = float(vehicle_height_m)
        self.serving: dict[str, int] = {}
        """Serving RSU index per vehicle id seen last period."""
        self.handovers_total = 0

    def median_gain_db(self, x_m: ArrayLike, y_m: ArrayLike) -> NDArray[np.float64]:
        """``-PL`` toward every RSU [dB], shape [N, R]."""
        x_m = np.asarray(x_m, dtype=np.float64)
        y_m = np.asarray(y_m, dtype=np.float64)
        distance_m = np.hypot(
            x_m[:, np.newaxis] - self.rsu_xy_m[:, 0], y_m[:, np.newaxis] - self.rsu_xy_m[:, 1]
        )
        return -v2i_pathloss_db(distance_m, self.rsu_height_m, self.vehicle_height_m)

    def update(
        self, ids: ArrayLike, x_m: ArrayLike, y_m: ArrayLike, counted: ArrayLike | None = None
    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Associate the vehicles of a snapshot: ids [N] str, positions [m] [N].

        ``counted`` [N] bool: the vehicles whose handovers are counted (the connected ones;
        default all). Returns (serving RSU index per vehicle [N], handovers into each RSU
        since the last update [R]); vehicles no longer present are forgotten.
        """
        ids = [str(v) for v in np.asarray(ids)]
        counted = np.ones(len(ids), dtype=bool) if counted is None else np.asarray(counted)
        num_rsus = len(self.rsu_xy_m)
        handovers_in = np.zeros(num_rsus, dtype=np.int64)
        serving = np.zeros(len(ids), dtype=np.int64)
        if ids:
            gain_db = self.median_gain_db(x_m, y_m)
            best = np.argmax(gain_db, axis=1)  # first maximum: lowest index on ties
            for i, vehicle_id in enumerate(ids):
                previous = self.serving.get(vehicle_id)
                chosen = int(best[i])
                if previous is not None and gain_db[i, chosen] < gain_db[i, previous] + (
                    self.margin_db
                ):
                    chosen = previous
                if previous is not None and chosen != previous and counted[i]:
                    handovers_in[chosen] += 1
                serving[i] = chosen
        self.serving = {v: int(r) for v, r in zip(ids, serving, strict=True)}
        self.handovers_total += int(handovers_in.sum())
        return serving, handovers_in
