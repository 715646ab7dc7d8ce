"""fdi+smooth (runtime/seams.h) re-implemented in numpy: each texel's label is its best camera,
with hysteresis and a fade over views when state may be kept; t_m is its labels' mix over a
Gaussian disc (sigma radius / 2) through the seam map, over the cameras that see it."""
import numpy as np
import machtex

NONE = machtex.NO_CAMERA


class NumpySmooth(machtex.SeamStrategy):
    def __init__(self, radius=3.0, t_n_cameras=4):
        super().__init__()
        self.name, self.radius, self.t_n_cameras, self.to = "numpy-smooth", radius, t_n_cameras, None

    def prepare(self, asset, neighbourhood):
        first, texel, offset = neighbourhood.taps(asset, self.radius)
        sigma = np.float32(max(self.radius * 0.5, 1e-3))
        self.k = np.exp(np.float32(-0.5) * (offset.astype(np.float32) ** 2).sum(1) / (sigma * sigma))
        self.tap_record = np.repeat(np.arange(len(first) - 1), np.diff(first))
        self.tap_source = asset.record_image().ravel()[texel]  # the record each tap reads
        self.cameras = len(asset.cameras)
        self.t_m = np.zeros((len(asset.texels), self.cameras, 3), np.float32)  # t_m per (record, camera)
        self.sees = np.zeros((len(asset.texels), self.cameras), bool)
        self.t_m[asset.sample_records(), asset.samples["camera"]] = asset.decode_samples()[1]
        self.sees[asset.sample_records(), asset.samples["camera"]] = True
        self.to = None

    def reset(self):
        self.to = None

    def choose(self, view):
        c, t = view.candidates, view.temporal
        p = c["camera"][:, 0].astype(np.int64)  # this view's label: the best camera
        fade = min(max(t.fade_views, 1), 255) if t else 1
        if t is None or self.to is None:
            to, frm, age = p, p.copy(), np.full(len(p), 255)
        else:
            to, frm, age = self.to, self.frm, self.age
            fresh = (p == NONE) | (to == NONE)
            age = np.where(fresh, 255, np.minimum(age + 1, 255))
            w = lambda cam: np.where(c["camera"] == cam[:, None], c["weight"], np.float32(0)).max(1)
            change = ~fresh & (p != to) & (w(p) - w(to) > np.float32(max(t.hysteresis, 0)))
            frm = np.where(fresh, p, np.where(change, to, frm))
            to, age = np.where(fresh | change, p, to), np.where(change, 1, age)
        self.to, self.frm, self.age = (to, frm, age) if t else (None, None, None)
        a = np.where((age < fade) & (frm != to), age.astype(np.float32) / np.float32(fade), np.float32(1))
        s = self.tap_source
        ok = to[s] != NONE
        bins = np.concatenate([self.tap_record[ok] * self.cameras + to[s][ok],
                               self.tap_record[ok] * self.cameras + frm[s][ok]])
        weights = np.concatenate([(self.k * a[s])[ok], (self.k * (1 - a[s]))[ok]])
        shares = np.bincount(bins, weights, len(p) * self.cameras).reshape(len(p), self.cameras)
        shares = np.where(self.sees, shares, 0)
        total = shares.sum(1)
        lone = (total <= 0) & (to != NONE)  # no neighbour's camera sees it: its own label
        shares[lone, to[lone]], total[lone] = 1, 1
        t_m = np.einsum("rc,rcx->rx", shares / np.maximum(total, 1e-30)[:, None], self.t_m)
        own = shares[np.arange(len(p)), np.where(to == NONE, 0, to)] >= shares.max(1)  # ties: the label
        return t_m.astype(np.float32), np.where(to == NONE, NONE, np.where(own, to, shares.argmax(1)))
