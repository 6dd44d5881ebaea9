"""Process-level runtime setup for SAPIEN (the CPU Vulkan driver), the project cache folder and
:func:`atomic_write`, the one crash-safe file write of both packages (dependency-free, so
``synmandex_envs`` and ``synmandex_data`` share it).

SAPIEN needs a Vulkan device even for state-only simulation. On machines without a GPU driver,
``scripts/install.sh`` unpacks Mesa's lavapipe into ``.vendor/vulkan``; this module points the
Vulkan loader at it, unless the user already chose a driver through ``VK_ICD_FILENAMES``.
"""
from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

REPO_ROOT = Path(__file__).resolve().parents[1]
PROJECT_ICD = REPO_ROOT / ".vendor" / "vulkan" / "lvp_icd.json"


def configure_vulkan() -> str | None:
    """Set ``VK_ICD_FILENAMES`` to the project's lavapipe when unset; returns the value in force.

    Must run before ``sapien`` is imported (the loader reads the variable once per process).
    """
    if not os.environ.get("VK_ICD_FILENAMES") and PROJECT_ICD.is_file():
        os.environ["VK_ICD_FILENAMES"] = str(PROJECT_ICD)
    return os.environ.get("VK_ICD_FILENAMES")


def cache_dir() -> Path:
    """Root of on-disk caches (URDFs, meshes, convex parts, SDF grids): ``SYNMANDEX_CACHE_DIR`` or ``<repo>/.cache/synmandex``."""
    path = Path(os.environ.get("SYNMANDEX_CACHE_DIR", REPO_ROOT / ".cache" / "synmandex"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def atomic_write(path: str | Path, content: bytes | str | Callable[[BinaryIO], object]) -> Path:
    """Write ``path`` through a temporary file in the same folder and ``os.replace``, so a crash or
    SIGKILL never leaves a partial file under the final name (readers see the old file or the new).

    ``content``: bytes, text (UTF-8), or a function that writes to the open binary file object it
    gets (e.g. ``lambda f: np.savez(f, **arrays)`` or ``lambda f: torch.save(obj, f)``). The temporary
    name is ``.<name>.<random>.tmp``: hidden and with a ``.tmp`` suffix, so globs such as ``*.json``
    never pick a leftover one up. Creates the parent folder; returns ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            if callable(content):
                content(fh)
            else:
                fh.write(content.encode() if isinstance(content, str) else content)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
