"""Point-cloud observations of the SynManDex tasks (a mixin of :class:`~.base.ObjectTableEnv`).

``pointcloud_source="synthetic"``: points pre-sampled on robot links, the object, task actors (bins,
clutter: ``Segment.TABLE``) and the table patch, moved by their poses every step; ``"rendered"``: the two
depth cameras' cloud, cropped to the table window and resampled to ``num_points`` with the same
expected per-segment shares. World frame, metres.
"""
from __future__ import annotations

import numpy as np
import torch

from synmandex_envs.observations import (
    PointSource,
    Segment,
    SyntheticPointCloud,
    link_point_sources,
    rendered_to_fixed,
    sample_meshes,
    split_budget,
    table_points,
)

DEFAULT_POINT_FRACTIONS = {Segment.OBJECT: 0.5, Segment.ROBOT: 0.4, Segment.TABLE: 0.1}
"""Share of the synthetic cloud's points per segment."""
HAND_AREA_WEIGHT = 4.0
"""Hand links get 4x their surface share of the robot's synthetic points (the hands matter most)."""


class TaskPointClouds:
    """``get_obs`` in ``pointcloud`` mode and the clouds' construction (needs the env's attributes)."""

    def get_obs(self, info: dict | None = None, unflattened: bool = False):
        if self.obs_mode != "pointcloud":
            return super().get_obs(info, unflattened=unflattened)
        if info is None:
            info = self.get_info()
        if self.pointcloud_source == "synthetic":
            return dict(agent=self._get_obs_agent(), extra=self._get_obs_extra(info), pointcloud=self._synthetic_pc())
        obs = super().get_obs(info, unflattened=True)
        cloud = rendered_to_fixed(obs["pointcloud"], self._segment_lut, self.num_points, self._pc_generator,
                                  crop_box=(*self._table_crop(), -0.01, 1.5), fractions=self.point_fractions)
        return dict(agent=obs["agent"], extra=obs["extra"], pointcloud=cloud)

    def _build_synthetic_pointcloud(self) -> SyntheticPointCloud:
        budget = split_budget(self.num_points, self.point_fractions)
        rng = np.random.default_rng(self.pointcloud_seed)
        sources = []
        if budget.get(Segment.ROBOT, 0):
            hands = {l.name: HAND_AREA_WEIGHT for side in ("left", "right") for l in self.agent.hand_links[side]}
            sources += link_point_sources(self.agent.robot.get_links(), budget[Segment.ROBOT], rng, area_weight=hands)
        if budget.get(Segment.OBJECT, 0):
            per_env = np.stack([sample_meshes([a.mesh], budget[Segment.OBJECT], np.random.default_rng(
                [self.pointcloud_seed, i])) for i, a in enumerate(self.assets)])
            sources.append(PointSource("object", Segment.OBJECT, per_env, pose=lambda: self.obj.pose.raw_pose,
                                       body=self.obj if self.num_envs == 1 else None))
        n_table = budget.get(Segment.TABLE, 0)
        if n_table:
            extra = self._scene_point_sources(n_table, rng)
            used = sum(s.local_points.shape[-2] for s in extra)
            sources += extra
            if n_table - used > 0:
                sources.append(PointSource("table", Segment.TABLE, table_points(self._table_crop(), n_table - used, rng)))
        return SyntheticPointCloud(sources, self.num_envs, self.device)

    def _scene_point_sources(self, count: int, rng: np.random.Generator) -> list[PointSource]:
        """Subclass hook: ``Segment.TABLE`` point sources of task actors, at most ``count`` points in all
        (the table plane gets the rest)."""
        return []

    def _crop_xy(self) -> list[tuple[float, float]]:
        """World xy points the clouds' table window must cover (the object's start; tasks add targets)."""
        return [self.object_xy]

    def _table_crop(self) -> tuple[float, float, float, float]:
        """xy window of the clouds (both sources): the table around :meth:`_crop_xy` (+-0.4 m in x, +-0.5 m in y)."""
        xmin, xmax, ymin, ymax = self.table_spec.extent_xy
        xs = [p[0] for p in self._crop_xy()]
        ys = [p[1] for p in self._crop_xy()]
        return (max(xmin, min(xs) - 0.4), min(xmax, max(xs) + 0.4), max(ymin, min(ys) - 0.5), min(ymax, max(ys) + 0.5))

    def _build_segment_lut(self) -> torch.Tensor:
        id_map = self.segmentation_id_map
        lut = torch.full((max(id_map) + 1,), -1, dtype=torch.long)
        robot_names = {l.name for l in self.agent.robot.get_links()}
        for seg_id, thing in id_map.items():
            name = getattr(thing, "name", "")
            if thing is self.obj or name.startswith("object"):
                lut[seg_id] = int(Segment.OBJECT)
            elif name == "table" or name in self.scene_actor_names:
                lut[seg_id] = int(Segment.TABLE)
            elif name in robot_names:
                lut[seg_id] = int(Segment.ROBOT)
        return lut.to(self.device)
