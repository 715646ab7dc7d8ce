"""A seam strategy that is not built in: edge-preserving bilateral label smoothing.

Every texel's two candidate cameras vote for themselves with their fitness weights. The votes are
averaged over a Gaussian disc (sigma = radius / 2) that continues through the seam map, each
neighbour's vote weighted also by a range kernel exp(-(g_t - g_u)^2 / (2 sigma_range^2)) on the
guide g: the texel's strongest t_m over the photos, as a step of sRGB luma (the quantity `cut`
thresholds). Votes therefore spread along an edge structure and along plain wall, but not from
one onto the other, so an edge takes one camera over its length (as `cut` does, without a
threshold or tiles) and label changes settle where t_m is weak. The label is the camera with the
largest smoothed vote among those that see the texel, and t_m comes from it alone. With temporal
state the votes are an exponential moving average over views (`memory` of the previous ones).
Parameters are set from the built-in strategies' defaults, not tuned on the figures.
"""
import numpy as np
import machtex

NONE = machtex.NO_CAMERA


def srgb(linear):
    x = np.clip(linear, 0, 1)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def luma(rgb):
    return rgb @ np.array([0.2126, 0.7152, 0.0722], np.float32)


class BilateralLabels(machtex.SeamStrategy):
    def __init__(self, radius=3.0, sigma_range=0.05, memory=0.5, t_n_cameras=4):
        super().__init__()
        self.name, self.t_n_cameras = "bilateral", t_n_cameras
        self.radius, self.sigma_range, self.memory = radius, sigma_range, memory
        self.votes = None

    def prepare(self, asset, neighbourhood):
        records, cameras = len(asset.texels), len(asset.cameras)
        t_n, t_m, _ = asset.decode_samples()
        sample_record = asset.sample_records()
        step = np.abs(luma(srgb(t_n + t_m)) - luma(srgb(t_n))).astype(np.float32)
        guide = np.zeros(records, np.float32)
        np.maximum.at(guide, sample_record, step)
        first, texel, offset = neighbourhood.taps(asset, self.radius)
        self.tap_record = np.repeat(np.arange(records, dtype=np.int32), np.diff(first))
        self.tap_source = asset.record_image().ravel()[texel]
        sigma = max(self.radius * 0.5, 1e-3)
        spatial = np.exp(-0.5 * (offset.astype(np.float32) ** 2).sum(1) / sigma**2)
        difference = guide[self.tap_record] - guide[self.tap_source]
        self.tap_weight = (spatial * np.exp(-0.5 * (difference / self.sigma_range) ** 2)).astype(np.float32)
        self.t_m = np.zeros((records, cameras, 3), np.float32)
        self.sees = np.zeros((records, cameras), bool)
        self.t_m[sample_record, asset.samples["camera"]] = t_m
        self.sees[sample_record, asset.samples["camera"]] = True
        self.cameras, self.votes = cameras, None

    def reset(self):
        self.votes = None

    def choose(self, view):
        c = view.candidates
        records, s = len(c), self.tap_source
        votes = np.zeros(records * self.cameras)
        for j in range(2):  # each neighbour's two candidates, by their weights
            camera = c["camera"][s, j].astype(np.int64)
            ok = camera != NONE
            weight = self.tap_weight[ok] * c["weight"][s, j][ok]
            votes += np.bincount(self.tap_record[ok] * self.cameras + camera[ok], weight, len(votes))
        votes = votes.reshape(records, self.cameras)
        if view.temporal is not None and self.votes is not None:
            votes = self.memory * self.votes + (1 - self.memory) * votes
        self.votes = votes if view.temporal is not None else None
        masked = np.where(self.sees, votes, -1)  # only cameras that see the texel
        label = np.where(masked.max(1) > 0, masked.argmax(1), c["camera"][:, 0]).astype(np.int64)
        seen = view.seen
        label = np.where(seen, label, 0)
        t_m = self.t_m[np.arange(records), label]
        return t_m, np.where(seen, label, NONE)
