"""Tactel layout (matrix with cut-outs) and per-tactel calibration of a skin patch.

Frames and conventions
----------------------
The *skin frame* lies on the skin surface: ``x`` along the matrix rows' advance (on the forearm: from
the elbow joint towards the wrist, so ``x`` of a contact is the paper's ``c``), ``y`` across, ``z``
the outward surface normal. A layout is a ``rows x cols`` matrix of cells at a fixed ``pitch``; cell
``(r, k)`` has the nominal centre ``origin + (r * pitch, k * pitch)``; cells marked ``.`` in the
mask are cut-outs with no tactel. Tactels are numbered row-major over the existing cells, so a
pressure image (``rows x cols``) and a tactel vector (``n``) convert with :meth:`SkinLayout.to_image`
and :meth:`SkinLayout.from_image`.

The *calibration* holds each tactel's measured position (the paper's 3D scan of the mounted skin:
the nominal grid plus mounting errors) and which tactels are dead. The simulation places its tactels
there and feature extraction weights with the same positions.
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

__all__ = ["SkinLayout", "SkinCalibration", "LayoutError", "make_calibration", "LAYOUT_FIELDS",
           "LayoutPoints", "pack_layout_points", "unpack_layout_points"]


class LayoutError(ValueError):
    """A layout or calibration file is malformed; the message names the file and field."""


@dataclass(frozen=True)
class SkinLayout:
    """A matrix of tactel cells with cut-outs (``mask[r, k]`` is True where a tactel exists)."""

    name: str
    pitch_m: float
    origin_m: tuple[float, float]
    mask: np.ndarray  # (rows, cols) bool
    scan_controllers: int = 1

    @property
    def rows(self) -> int:
        return int(self.mask.shape[0])

    @property
    def cols(self) -> int:
        return int(self.mask.shape[1])

    @property
    def count(self) -> int:
        return int(self.mask.sum())

    @property
    def cell_index(self) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) index of every tactel, row-major order."""
        return np.nonzero(self.mask)

    def nominal_xy(self) -> np.ndarray:
        """(n, 2) nominal tactel centres in the skin frame [m]."""
        r, k = self.cell_index
        return np.column_stack([self.origin_m[0] + r * self.pitch_m,
                                self.origin_m[1] + k * self.pitch_m])

    def to_image(self, values: np.ndarray, fill: float = 0.0) -> np.ndarray:
        """Tactel vector (n,) -> image (rows, cols), ``fill`` in cut-outs."""
        img = np.full(self.mask.shape, fill, dtype=np.float32)
        img[self.mask] = values
        return img

    def from_image(self, image: np.ndarray) -> np.ndarray:
        """Image (rows, cols) -> tactel vector (n,)."""
        return np.asarray(image)[self.mask]

    def scan_blocks(self) -> list[range]:
        """Rows scanned by each read-out controller (contiguous blocks, in parallel)."""
        bounds = np.linspace(0, self.rows, self.scan_controllers + 1).round().astype(int)
        return [range(a, b) for a, b in zip(bounds[:-1], bounds[1:])]

    def row_sample_offsets(self, frame_period_s: float) -> np.ndarray:
        """(rows,) time of each row's sample after the scan start [s].

        Each controller scans its block row by row; all controllers share one row clock whose
        period is ``frame_period_s / (longest block)``, so the frame completes in one period.
        """
        blocks = self.scan_blocks()
        row_period = frame_period_s / max(len(b) for b in blocks)
        offsets = np.empty(self.rows)
        for block in blocks:
            for i, row in enumerate(block):
                offsets[row] = i * row_period
        return offsets

    def subdivided(self, factor: int) -> "SkinLayout":
        """The same skin area with each cell split into ``factor x factor`` cells (benchmarks)."""
        if factor == 1:
            return self
        pitch = self.pitch_m / factor
        shift = (self.pitch_m - pitch) / 2
        mask = np.kron(self.mask, np.ones((factor, factor), dtype=bool))
        return SkinLayout(f"{self.name}_x{factor}", pitch,
                          (self.origin_m[0] - shift, self.origin_m[1] - shift), mask,
                          self.scan_controllers)

    @classmethod
    def load(cls, path: str | Path) -> "SkinLayout":
        """Read a layout YAML file (keys: name, pitch_m, origin_m, scan_controllers, mask)."""
        path = Path(path)
        try:
            doc = yaml.safe_load(path.read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise LayoutError(f"{path}: cannot read layout: {exc}") from exc
        for key in ("name", "pitch_m", "origin_m", "mask"):
            if key not in doc:
                raise LayoutError(f"{path}: missing field '{key}'")
        lines = [ln.strip() for ln in str(doc["mask"]).splitlines() if ln.strip()]
        widths = {len(ln) for ln in lines}
        if len(widths) != 1:
            raise LayoutError(f"{path}: field 'mask' has rows of different lengths {sorted(widths)}")
        if any(set(ln) - {"#", "."} for ln in lines):
            raise LayoutError(f"{path}: field 'mask' may hold only '#' (tactel) and '.' (cut-out)")
        mask = np.array([[ch == "#" for ch in ln] for ln in lines], dtype=bool)
        pitch = float(doc["pitch_m"])
        if not pitch > 0:
            raise LayoutError(f"{path}: field 'pitch_m' must be > 0, got {pitch}")
        origin = tuple(float(v) for v in doc["origin_m"])
        if len(origin) != 2:
            raise LayoutError(f"{path}: field 'origin_m' must be [x, y]")
        controllers = int(doc.get("scan_controllers", 1))
        if not 1 <= controllers <= mask.shape[0]:
            raise LayoutError(f"{path}: field 'scan_controllers' must be in [1, rows]")
        return cls(str(doc["name"]), pitch, origin, mask, controllers)


@dataclass(frozen=True)
class SkinCalibration:
    """Measured tactel positions (skin frame) and dead flags, in the layout's tactel order."""

    layout: SkinLayout
    positions_m: np.ndarray  # (n, 3)
    dead: np.ndarray  # (n,) bool

    def __post_init__(self):
        n = self.layout.count
        if self.positions_m.shape != (n, 3) or self.dead.shape != (n,):
            raise LayoutError(f"calibration has {len(self.positions_m)} tactels, layout "
                              f"'{self.layout.name}' has {n}")

    @property
    def xy(self) -> np.ndarray:
        return self.positions_m[:, :2]

    def to_csv(self, header_comment: str = "") -> str:
        out = io.StringIO()
        for line in header_comment.splitlines():
            out.write(f"# {line}\n")
        w = csv.writer(out, lineterminator="\n")
        w.writerow(["tactel_id", "row", "col", "x_m", "y_m", "z_m", "dead"])
        rows, cols = self.layout.cell_index
        for i, (r, k) in enumerate(zip(rows, cols)):
            x, y, z = self.positions_m[i]
            w.writerow([i, int(r), int(k), f"{x:.7f}", f"{y:.7f}", f"{z:.7f}", int(self.dead[i])])
        return out.getvalue()

    @classmethod
    def load(cls, path: str | Path, layout: SkinLayout) -> "SkinCalibration":
        """Read a calibration CSV (``tactel_id,row,col,x_m,y_m,z_m,dead``) for ``layout``."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise LayoutError(f"{path}: cannot read calibration: {exc}") from exc
        body = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
        reader = csv.DictReader(body)
        rows, cols = layout.cell_index
        n = layout.count
        pos = np.full((n, 3), np.nan)
        dead = np.zeros(n, dtype=bool)
        seen = np.zeros(n, dtype=bool)
        for line_no, rec in enumerate(reader, start=2):
            try:
                i = int(rec["tactel_id"])
                r, k = int(rec["row"]), int(rec["col"])
                xyz = [float(rec["x_m"]), float(rec["y_m"]), float(rec["z_m"])]
                is_dead = int(rec["dead"]) != 0
            except (KeyError, TypeError, ValueError) as exc:
                raise LayoutError(f"{path}: data row {line_no}: malformed ({exc})") from exc
            if not 0 <= i < n:
                raise LayoutError(f"{path}: data row {line_no}: field 'tactel_id' {i} not in [0, {n})")
            if (rows[i], cols[i]) != (r, k):
                raise LayoutError(f"{path}: data row {line_no}: tactel {i} is at row/col "
                                  f"{rows[i]}/{cols[i]} in layout '{layout.name}', file says {r}/{k}")
            if not np.all(np.isfinite(xyz)):
                raise LayoutError(f"{path}: data row {line_no}: non-finite position")
            pos[i], dead[i], seen[i] = xyz, is_dead, True
        if not seen.all():
            raise LayoutError(f"{path}: {int((~seen).sum())} tactels of layout '{layout.name}' missing "
                              f"(first id {int(np.argmin(seen))})")
        return cls(layout, pos, dead)


def make_calibration(layout: SkinLayout, seed: int, *, offset_std_m: float = 1.0e-3,
                     rotation_std_rad: float = np.deg2rad(0.5), jitter_std_m: float = 0.2e-3,
                     height_std_m: float = 0.1e-3, dead_count: int = 3) -> SkinCalibration:
    """Emulate the 3D-scan calibration of a hand-mounted skin.

    The sheet is placed with a rigid in-plane error (offset, rotation about ``z``) plus a small
    per-tactel jitter (stretch of the flexible PCB) and a surface height error; ``dead_count``
    tactels are found dead.
    """
    rng = np.random.default_rng(seed)
    xy = layout.nominal_xy()
    centre = xy.mean(axis=0)
    theta = rng.normal(0.0, rotation_std_rad)
    rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    offset = rng.normal(0.0, offset_std_m, size=2)
    mounted = (xy - centre) @ rot.T + centre + offset
    mounted += rng.normal(0.0, jitter_std_m, size=mounted.shape)
    z = rng.normal(0.0, height_std_m, size=len(xy))
    dead = np.zeros(len(xy), dtype=bool)
    if dead_count:
        dead[rng.choice(len(xy), size=dead_count, replace=False)] = True
    return SkinCalibration(layout, np.column_stack([mounted, z]), dead)


# the skin/layout message's per-tactel fields (sensor_msgs/PointCloud2, float32 each)
LAYOUT_FIELDS = ("x", "y", "z", "row", "col", "sample_offset_s", "dead")


@dataclass(frozen=True)
class LayoutPoints:
    """Per tactel (tactel id = index): calibrated position, cell, row sample offset, dead."""

    positions_m: np.ndarray  # (n, 3)
    rows: np.ndarray  # (n,) int
    cols: np.ndarray  # (n,) int
    sample_offsets_s: np.ndarray  # (n,)
    dead: np.ndarray  # (n,) bool


def pack_layout_points(positions_m, rows, cols, sample_offsets_s, dead) -> np.ndarray:
    """The (n, 7) float32 table of :data:`LAYOUT_FIELDS` the layout message carries."""
    return np.column_stack([positions_m, rows, cols, sample_offsets_s, dead]).astype(np.float32)


def unpack_layout_points(table: np.ndarray) -> LayoutPoints:
    """The reader of :func:`pack_layout_points` (values as float32 carried them)."""
    d = np.asarray(table, dtype=np.float32).astype(float)
    return LayoutPoints(d[:, :3], d[:, 3].astype(int), d[:, 4].astype(int), d[:, 5],
                        d[:, 6] > 0.5)
