"""Keep the LeRobot dataset library off the network.

``LeRobotDataset`` falls back to the Hugging Face Hub (``snapshot_download``, version look-ups)
when a local load fails; SynManDex datasets are local by design, so every library call made by this
package runs inside :func:`hub_offline`, which turns such a fallback into an immediate error.
"""
from __future__ import annotations

import contextlib
import os

_ENV = ("HF_HUB_OFFLINE", "HF_DATASETS_OFFLINE")


@contextlib.contextmanager
def hub_offline(quiet: bool = True):
    """Offline mode for huggingface_hub and datasets (env vars and the already-read module
    constants), and, with ``quiet``, no ``datasets`` progress bars; everything restored on exit."""
    saved_env = {k: os.environ.get(k) for k in _ENV}
    for k in _ENV:
        os.environ[k] = "1"
    # The env vars are read at import time: set them first, then patch the module constants.
    import datasets.config as ds_config
    import datasets.utils.logging as ds_logging
    import huggingface_hub.constants as hub_constants
    from huggingface_hub.utils import reset_sessions

    saved = (hub_constants.HF_HUB_OFFLINE, ds_config.HF_HUB_OFFLINE)
    bars = ds_logging.is_progress_bar_enabled()
    hub_constants.HF_HUB_OFFLINE = True
    ds_config.HF_HUB_OFFLINE = True
    # huggingface_hub decides "offline" when it creates its (cached, per-thread) HTTP session: a
    # session made earlier while online would still reach the Hub, so drop the cached ones.
    reset_sessions()
    if quiet:
        ds_logging.disable_progress_bar()
    try:
        yield
    finally:
        hub_constants.HF_HUB_OFFLINE, ds_config.HF_HUB_OFFLINE = saved
        reset_sessions()
        if quiet and bars:
            ds_logging.enable_progress_bar()
        for k, v in saved_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def lerobot_dataset_class():
    """``ledataset``'s ``LeRobotDataset``, imported offline (the import is slow: done on first use)."""
    with hub_offline():
        from ledataset.datasets.lerobot_dataset import LeRobotDataset
    return LeRobotDataset
