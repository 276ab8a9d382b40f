"""EXR reading/writing for the cross-renderer scripts (OpenEXR's Python binding, f32, ZIP)."""

from __future__ import annotations

import json
import datetime
import platform
import sys
from pathlib import Path

import numpy as np
import OpenEXR


def write_exr(path: str | Path, img: np.ndarray) -> None:
    """img: (H, W) -> channel Y; (H, W, 3) -> R,G,B; (H, W, 4) -> R,G,B,A. Row 0 = top row."""
    img = np.ascontiguousarray(img, dtype=np.float32)
    name = {2: "Y"}.get(img.ndim) or {3: "RGB", 4: "RGBA"}[img.shape[2]]
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {name: img}) as f:
        f.write(str(path))


def read_exr(path: str | Path) -> np.ndarray:
    with OpenEXR.File(str(path)) as f:
        ch = f.channels()
        for key in ("RGBA", "RGB", "Y"):
            if key in ch:
                return np.asarray(ch[key].pixels, dtype=np.float32)
        raise ValueError(f"{path}: no RGBA/RGB/Y channels (have {list(ch)})")


def write_manifest(path: str | Path, info: dict) -> None:
    base = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "command": " ".join(sys.argv),
    }
    base.update(info)
    Path(path).write_text(json.dumps(base, indent=2) + "\n")
