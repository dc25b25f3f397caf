"""The data contract: one HDF5 file per scene in the AI2-THOR scene-dump schema.

==========================  =====================  ===========================================
key                         shape, dtype           meaning
==========================  =====================  ===========================================
``observation``             (N, H, W, 3) uint8     first-person RGB view of state i
``resnet_feature``          (N, K, D) float        K feature vectors of that view (crop 0 used)
``location``                (N, 2) float           x, y in metres on the 0.5 m grid
``rotation``                (N,) number            heading in degrees: 0, 90, 180 or 270
``graph``                   (N, 4) int             next state for actions 0 forward, 1 right,
                                                   2 left, 3 backward; -1 = blocked
``shortest_path_distance``  (N, N) int             steps from i to j; -1 = unreachable
==========================  =====================  ===========================================

Readers accept int32/int64 and float32/float64, K >= 1 and any D. :func:`validate_scene`
checks every key and, unless told not to, that a breadth-first search over ``graph`` gives
``shortest_path_distance``. Every error names the file, the key and the first offending index.
Our writers add attributes (``source``, ``seed``, ``encoder``, ...) so that a synthetic feature
is never mistaken for a ResNet-50 ImageNet one.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import h5py
import numpy as np

from pipeline.common.errors import InputError
from pipeline.common.io import atomic_path

ACTIONS = ("forward", "turn_right", "turn_left", "backward")
NUM_ACTIONS = len(ACTIONS)
KEYS = ("observation", "resnet_feature", "location", "rotation", "graph", "shortest_path_distance")
HEADINGS = (0, 90, 180, 270)


class SceneError(InputError):
    """A scene dump breaks the contract. The message names file, key and first bad index."""


@dataclass(frozen=True, eq=False)
class Scene:
    """One scene held in memory, in the contract's own layout (see the module docstring).

    ``distance`` may be ``None`` for a scene too large for an N x N matrix; it is then
    computed per target by :mod:`pipeline.scenes.graph` when needed.
    """

    observation: np.ndarray  # (N, H, W, 3) uint8
    resnet_feature: np.ndarray  # (N, K, D) float32: the encoder's features (the THOR schema's name;
    # a dump's `encoder` attribute says which network made them, e.g. EfficientNet-Lite0 for ours)
    location: np.ndarray  # (N, 2) float32
    rotation: np.ndarray  # (N,) int64
    graph: np.ndarray  # (N, 4) int64
    distance: np.ndarray | None  # (N, N) int32 or None
    attrs: Mapping[str, Any] = field(default_factory=dict)
    name: str = "scene"

    @property
    def num_states(self) -> int:
        return int(self.graph.shape[0])

    @property
    def feature_dim(self) -> int:
        return int(self.resnet_feature.shape[2])

    def features(self, crop: int = 0) -> np.ndarray:
        """The (N, D) float32 feature matrix of one crop (the study uses crop 0)."""
        return np.ascontiguousarray(self.resnet_feature[:, crop, :], dtype=np.float32)


def _fail(source: str, key: str, msg: str) -> SceneError:
    return SceneError(f"{source}: key '{key}': {msg}")


def _first_index(mask: np.ndarray) -> tuple[int, ...]:
    idx = np.argwhere(mask)[0]
    return tuple(int(i) for i in idx)


def _check_dtype(arr: np.ndarray, kinds: str, source: str, key: str, expected: str) -> None:
    if arr.dtype.kind not in kinds:
        raise _fail(source, key, f"dtype {arr.dtype} not accepted; expected {expected}")


def validate_scene(scene: Scene, source: str = "<memory>", *, check_distances: bool = True) -> None:
    """Raise :class:`SceneError` if ``scene`` breaks the contract; return None otherwise."""
    g = scene.graph
    if g.ndim != 2 or g.shape[1] != NUM_ACTIONS:
        raise _fail(source, "graph", f"shape {g.shape}; expected (N, {NUM_ACTIONS})")
    _check_dtype(g, "iu", source, "graph", "int32 or int64")
    n = g.shape[0]
    if n == 0:
        raise _fail(source, "graph", "the scene is empty (N = 0 states)")
    bad = (g < -1) | (g >= n)
    if bad.any():
        i, a = _first_index(bad)
        raise _fail(source, "graph", f"index [{i}, {a}] = {g[i, a]} is out of range; expected -1 or 0..{n - 1}")

    obs = scene.observation
    if obs.ndim != 4 or obs.shape[0] != n or obs.shape[3] != 3:
        raise _fail(source, "observation", f"shape {obs.shape}; expected ({n}, H, W, 3)")
    if obs.dtype != np.uint8:
        raise _fail(source, "observation", f"dtype {obs.dtype} not accepted; expected uint8")

    feat = scene.resnet_feature
    if feat.ndim != 3 or feat.shape[0] != n or feat.shape[1] < 1 or feat.shape[2] < 1:
        raise _fail(source, "resnet_feature", f"shape {feat.shape}; expected ({n}, K >= 1, D >= 1)")
    _check_dtype(feat, "f", source, "resnet_feature", "float32 or float64")
    finite = np.isfinite(feat)
    if not finite.all():
        i, k, d = _first_index(~finite)
        raise _fail(source, "resnet_feature", f"non-finite value {feat[i, k, d]} at index [{i}, {k}, {d}]")

    loc = scene.location
    if loc.shape != (n, 2):
        raise _fail(source, "location", f"shape {loc.shape}; expected ({n}, 2)")
    _check_dtype(loc, "fiu", source, "location", "float32 or float64")
    if not np.isfinite(loc).all():
        raise _fail(source, "location", f"non-finite value at index {_first_index(~np.isfinite(loc))}")

    rot = scene.rotation
    if rot.shape != (n,):
        raise _fail(source, "rotation", f"shape {rot.shape}; expected ({n},)")
    _check_dtype(rot, "fiu", source, "rotation", "a number in degrees")
    ok = np.isin(np.round(rot.astype(np.float64)) % 360, HEADINGS) & np.isfinite(rot)
    if not ok.all():
        (i,) = _first_index(~ok)
        raise _fail(source, "rotation", f"index [{i}] = {rot[i]}; expected one of {HEADINGS}")

    if scene.distance is not None:
        d = scene.distance
        if d.shape != (n, n):
            raise _fail(source, "shortest_path_distance", f"shape {d.shape}; expected ({n}, {n})")
        _check_dtype(d, "iu", source, "shortest_path_distance", "int32 or int64")
        if check_distances:
            from pipeline.scenes.graph import all_pairs_distances

            bfs = all_pairs_distances(g)
            wrong = bfs != d
            if wrong.any():
                i, j = _first_index(wrong)
                raise _fail(
                    source,
                    "shortest_path_distance",
                    f"index [{i}, {j}] = {d[i, j]} but a breadth-first search over 'graph' gives {bfs[i, j]}",
                )


def _read_array(fh: h5py.File, key: str, source: str) -> np.ndarray:
    if key not in fh:
        present = ", ".join(sorted(fh.keys())) or "none"
        raise _fail(source, key, f"missing; the file has keys: {present}")
    return fh[key][()]


def read_scene(
    path: str | os.PathLike,
    *,
    validate: bool = True,
    check_distances: bool = True,
    load_observation: bool = True,
    name: str | None = None,
) -> Scene:
    """Read and (by default) validate one scene dump.

    Arrays are normalised to the in-memory dtypes (int64 graph, int32 distances, float32
    features and locations). ``load_observation=False`` reads an (N, 1, 1, 3) placeholder
    instead of the images, for stages that need only features and graph.
    """
    path = Path(path)
    source = str(path)
    if not path.exists():
        raise SceneError(f"{source}: file not found")
    try:
        fh = h5py.File(path, "r")
    except OSError as exc:
        raise SceneError(f"{source}: not a readable HDF5 file ({exc})") from exc
    with fh:
        missing = [key for key in KEYS if key not in fh]
        if missing:
            present = ", ".join(sorted(fh.keys())) or "none"
            raise _fail(source, missing[0], f"missing; the file has keys: {present}")
        graph = _read_array(fh, "graph", source)
        if load_observation:
            obs = _read_array(fh, "observation", source)
        else:
            ds = fh["observation"]
            obs = np.zeros((ds.shape[0], 1, 1, ds.shape[-1] if ds.ndim == 4 else 3), np.uint8)
            if ds.dtype != np.uint8:
                raise _fail(source, "observation", f"dtype {ds.dtype} not accepted; expected uint8")
            if ds.ndim != 4:
                raise _fail(source, "observation", f"shape {ds.shape}; expected (N, H, W, 3)")
        scene = Scene(
            observation=obs,
            resnet_feature=_read_array(fh, "resnet_feature", source),
            location=_read_array(fh, "location", source),
            rotation=_read_array(fh, "rotation", source),
            graph=graph,
            distance=_read_array(fh, "shortest_path_distance", source),
            attrs={k: (v.decode() if isinstance(v, bytes) else v) for k, v in fh.attrs.items()},
            name=name or path.stem,
        )
    if validate:
        validate_scene(scene, source, check_distances=check_distances)
    return Scene(
        observation=scene.observation,
        resnet_feature=scene.resnet_feature.astype(np.float32, copy=False),
        location=scene.location.astype(np.float32, copy=False),
        rotation=np.round(scene.rotation.astype(np.float64)).astype(np.int64) % 360,
        graph=scene.graph.astype(np.int64, copy=False),
        distance=None if scene.distance is None else scene.distance.astype(np.int32, copy=False),
        attrs=scene.attrs,
        name=scene.name,
    )


def write_scene(path: str | os.PathLike, scene: Scene, *, compression: str | None = "gzip") -> None:
    """Validate ``scene`` and write it atomically; nothing is written if it is invalid.

    Attribute values must be str, int, float or bool (HDF5 attributes).
    """
    path = Path(path)
    validate_scene(scene, str(path))
    if scene.distance is None:
        raise _fail(str(path), "shortest_path_distance", "is None; the contract needs the (N, N) matrix")
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as fh:
            fh.create_dataset("observation", data=scene.observation, compression=compression)
            fh.create_dataset("resnet_feature", data=scene.resnet_feature.astype(np.float32))
            fh.create_dataset("location", data=scene.location.astype(np.float32))
            fh.create_dataset("rotation", data=scene.rotation.astype(np.int64))
            fh.create_dataset("graph", data=scene.graph.astype(np.int64))
            fh.create_dataset("shortest_path_distance", data=scene.distance.astype(np.int32), compression=compression)
            for key, value in scene.attrs.items():
                fh.attrs[key] = value
