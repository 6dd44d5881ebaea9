"""GeoRT-style human -> robot retargeting (paper Sec. 3.2 "Mapping to Robot Pre-Grasps", Eq. 2-3,
App. B.2 Eq. 15-18; the Shadow variant of App. F through its spec).

- :mod:`.frames`: palm landmark frames, the human wrist <-> robot root correspondence, canonical coordinates.
- :mod:`.geort`: g_psi (per-finger MLPs); checkpoints; ``load_or_train`` (losses in :mod:`.geort_losses`,
  real-motion I/O in :mod:`.motion`, synthesized training hands in :mod:`.synmotion`).
- :mod:`.tipmetric`: the dex-retargeting fingertip convention and metric (wrist frame, R, x1.2), held-out split.
- :mod:`.tiprefine`: Eq. 3 with the wrist fixed (fingertip least squares + self-collision repair).
- :mod:`.heldout`: both metrics per method on frames the retargeter never saw.
- :mod:`.align`: Eq. 3 (wrist pose + joints in the object frame) and the relaxation toward the open pose.
- :mod:`.position_retarget`: the baseline, per-frame position retargeting (dex-retargeting style).
- :mod:`.compare`: residual / pinch / self-collision / timing scores, side by side.
- :mod:`.seeds`: ``retarget_pregrasps(HumanPreGrasp list, spec) -> RobotSeed list``; retarget-only baseline.
- :mod:`.selfcollision`: sphere self-collision of a hand spec (non-adjacent links).
- :mod:`.seedfilter`: the robot-side seed filter (penetration / table after retargeting, repair, oversampling).

Everything takes a :class:`~synmandex_envs.robots.spec.HandSpec`; nothing is specific to one hand.
Submodules are imported on use (``from synmandex_data.retarget.seeds import retarget_pregrasps``).
"""
