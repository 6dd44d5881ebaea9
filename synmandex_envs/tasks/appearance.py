"""Per-episode visual domain randomization of the table scene (paper App. I, Table 13).

Three parameters, drawn independently per episode:

- object diffuse colour: uniform in HSV, ``H in [0, 1], S in [0.3, 1], V in [0.3, 1]`` (a texture,
  e.g. a YCB mesh's, is dropped so the colour shows);
- table-top colour: uniform in RGB ``[0, 1]^3``;
- table-top roughness: uniform in ``[0.3, 0.9]``.

Only render materials change: geometry, physics and the synthetic point cloud are untouched, so
the randomization matters for rendered observations (cameras, ``pointcloud_source="rendered"``).
Off by default. The draw depends only on the episode seed, never on global RNG state, so a seeded
reset reproduces the same appearance. Parallel sub-scenes built from one actor builder share their
render materials, so one draw (from the first reset env's seed) colours every sub-scene.
"""
from __future__ import annotations

import colorsys
from dataclasses import dataclass, fields

import numpy as np
import sapien

_STREAM = 0x7AB13  # separates this RNG stream from the episode's other draws


class AppearanceError(ValueError):
    """A bad appearance-randomization setting (unknown key, empty or reversed range)."""


@dataclass(frozen=True)
class AppearanceRandomization:
    """Ranges ``(low, high)`` of Table 13; ``enabled=False`` leaves the scene's colours as built."""

    enabled: bool = False
    object_hue: tuple[float, float] = (0.0, 1.0)
    object_saturation: tuple[float, float] = (0.3, 1.0)
    object_value: tuple[float, float] = (0.3, 1.0)
    table_rgb: tuple[float, float] = (0.0, 1.0)
    table_roughness: tuple[float, float] = (0.3, 0.9)

    def __post_init__(self):
        for f in fields(self):
            if f.name == "enabled":
                continue
            low, high = (float(v) for v in getattr(self, f.name))
            if not 0.0 <= low <= high <= 1.0:
                raise AppearanceError(f"appearance {f.name} must satisfy 0 <= low <= high <= 1, got ({low}, {high})")
            object.__setattr__(self, f.name, (low, high))

    @classmethod
    def coerce(cls, value: "AppearanceRandomization | dict | bool | None") -> "AppearanceRandomization":
        """From a config dict (strict keys), a bool (Table 13 ranges on / off) or None (off)."""
        if isinstance(value, cls):
            return value
        if value is None or isinstance(value, bool):
            return cls(enabled=bool(value))
        if not isinstance(value, dict):
            raise AppearanceError(f"appearance must be a dict, a bool or None, got {type(value).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(value) - known)
        if unknown:
            raise AppearanceError(f"unknown appearance keys {unknown}; known: {sorted(known)}")
        return cls(**{k: (tuple(v) if isinstance(v, (list, tuple)) else v) for k, v in value.items()})


@dataclass(frozen=True)
class Appearance:
    """One episode's draw: RGB in [0, 1]."""

    object_rgb: tuple[float, float, float]
    table_rgb: tuple[float, float, float]
    table_roughness: float


def sample_appearance(cfg: AppearanceRandomization, episode_seed: int) -> Appearance:
    """The appearance of the episode reset with ``episode_seed``."""
    rng = np.random.default_rng(np.random.SeedSequence([int(episode_seed) % 2**63, _STREAM]))
    h, s, v = (rng.uniform(*r) for r in (cfg.object_hue, cfg.object_saturation, cfg.object_value))
    table = rng.uniform(cfg.table_rgb[0], cfg.table_rgb[1], size=3)
    rough = rng.uniform(*cfg.table_roughness)
    return Appearance(tuple(float(c) for c in colorsys.hsv_to_rgb(h, s, v)),
                      tuple(float(c) for c in table), float(rough))


def entity_materials(entity: sapien.Entity) -> list[sapien.render.RenderMaterial]:
    """Every render material of an entity's visual shapes (a mesh shape has one per part)."""
    body = entity.find_component_by_type(sapien.render.RenderBodyComponent)
    if body is None:
        return []
    out = []
    for shape in body.render_shapes:
        if isinstance(shape, sapien.render.RenderShapeTriangleMesh):
            out += [part.material for part in shape.parts]
        else:
            out.append(shape.material)
    return out


def table_top_material(entity: sapien.Entity) -> sapien.render.RenderMaterial:
    """The material of the table's top: its box visual with the largest footprint (the legs are thin)."""
    body = entity.find_component_by_type(sapien.render.RenderBodyComponent)
    boxes = [s for s in (body.render_shapes if body is not None else []) if isinstance(s, sapien.render.RenderShapeBox)]
    if not boxes:
        raise AppearanceError(f"entity {entity.name!r} has no box visual to treat as the table top")
    top = max(boxes, key=lambda s: float(s.half_size[0] * s.half_size[1]))
    return top.material


def apply_appearance(object_entity: sapien.Entity, table_entity: sapien.Entity, draw: Appearance) -> None:
    """Set one sub-scene's object colour and table-top colour / roughness."""
    for material in entity_materials(object_entity):
        material.base_color_texture = None
        material.set_base_color([*draw.object_rgb, 1.0])
    top = table_top_material(table_entity)
    top.set_base_color([*draw.table_rgb, 1.0])
    top.set_roughness(draw.table_roughness)
