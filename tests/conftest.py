import numpy as np
import pytest

from htetran_opt.model.robot import load_robot


@pytest.fixture(scope="session", autouse=True)
def _table_cache_dir(tmp_path_factory):
    """The suite's own disk cache of the lattice tables (never the user's ~/.cache)."""
    mp = pytest.MonkeyPatch()
    mp.setenv("HTETRAN_OPT_CACHE_DIR", str(tmp_path_factory.mktemp("htetran-opt-cache")))
    yield
    mp.undo()


@pytest.fixture(scope="session")
def robot():
    return load_robot()


def write_pgm(path, pixels: np.ndarray) -> None:
    """Binary PGM (P5), row 0 = top of the image."""
    pixels = np.asarray(pixels, dtype=np.uint8)
    h, w = pixels.shape
    path.write_bytes(f"P5\n{w} {h}\n255\n".encode() + pixels.tobytes())


def write_ros_yaml(path, image: str, resolution=0.05, origin=(0.0, 0.0, 0.0), **extra) -> None:
    lines = [f"image: {image}", f"resolution: {resolution}",
             f"origin: [{origin[0]}, {origin[1]}, {origin[2]}]",
             "negate: 0", "occupied_thresh: 0.65", "free_thresh: 0.196"]
    lines += [f"{k}: {v}" for k, v in extra.items()]
    path.write_text("\n".join(lines) + "\n")
