"""Writing results so that nothing is ever half-written: write to a temporary
file in the target folder, then rename it over the target."""
from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path


def git_commit(short: bool = False) -> str:
    """The project's commit (HEAD of the repository this file is in), "unknown" outside a git checkout: what a
    run's record and a page's header say they were made with."""
    import subprocess
    root = Path(__file__).resolve().parents[1]
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", *(["--short"] if short else []), "HEAD"],
                             capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out or "unknown"


def read_override_lines(path) -> list[str]:
    """A file of configuration overrides, one ``key=value`` a line (an FE reference's dem_overrides.txt): its
    non-blank lines, stripped."""
    return [line.strip() for line in Path(path).read_text().splitlines() if line.strip()]


def process_umask() -> int:
    """The process's umask, read without changing it (os.umask sets it to read it, which would let another
    thread's file be made with the wrong mode meanwhile)."""
    with contextlib.suppress(OSError, ValueError, StopIteration):
        with open("/proc/self/status") as status:
            return int(next(line for line in status if line.startswith("Umask:")).split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to ``path``; rename it to ``path`` on success.  The file gets the mode a
    plain open() would give it (0666 less the umask): mkstemp makes it 0600, which kept every output, the
    report included, from a group folder or a web server."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~process_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text(path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(path, obj) -> None:
    write_text(path, json.dumps(obj, indent=2, sort_keys=False, default=_jsonable) + "\n")


def write_csv(path, frame) -> None:
    """A pandas DataFrame as CSV, atomically."""
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, float_format="%.9g")


def save_figure(fig, path) -> None:
    """A matplotlib figure as PNG, atomically; the figure is closed."""
    import matplotlib.pyplot as plt
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=130, bbox_inches="tight", format="png")
    plt.close(fig)


def read_csv_with(path, needed, absent_hint: str):
    """A CSV as a pandas DataFrame that has every column of ``needed``; a missing file (with ``absent_hint``,
    what writes it) or column is a ConfigError naming it."""
    import pandas as pd
    from ccpj.errors import ConfigError
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such file ({absent_hint})")
    frame = pd.read_csv(path)
    missing = [c for c in needed if c not in frame.columns]
    if missing:
        raise ConfigError(f"{path}: missing column(s) {', '.join(missing)}; expected {', '.join(needed)}")
    return frame


def read_run_record(run_dir) -> dict:
    """A run folder's run.json as a dict, or {} when the folder has none (a measured curve)."""
    path = Path(run_dir) / "run.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def _jsonable(x):
    try:
        import numpy as np
        if isinstance(x, np.generic):
            return x.item()
        if isinstance(x, np.ndarray):
            return x.tolist()
    except ImportError:
        pass
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")
